//! Layer 5, the drives (section 9 of the paper): the ballscrew and DC-motor drive model
//! ([`actuator`]), the rigid body coupled to its drives, a third-order system, and its state
//! derivative ([`coupled`]), and the exact feed-forward along a trajectory with the Fig. 8
//! force components ([`feedforward`]).

pub mod actuator;
pub mod coupled;
pub mod feedforward;
