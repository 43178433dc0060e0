//! Layer 6, control in the loop: controllers that read the simulated machine's sensors and
//! set its drives' voltages. Empty in this version: a controller plugs into the simulator
//! through `sim::input::Input`, the seam this layer will fill (PID and computed torque are
//! planned).
