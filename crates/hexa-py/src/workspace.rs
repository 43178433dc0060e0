//! The workspace as methods of `hexapod.Machine`: `in_workspace`, `workspace_report`,
//! `workspace_slice` and `rotation_range`.

use core::ops::ControlFlow;

use hexa_core::kinematics::workspace::{
    check_slice, half_base_radius, report, rotation_range, slice, Workspace, WorkspaceReport,
};
use hexa_core::{Vector3, Vector6};
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{apply, thread_count, Output};
use crate::errors::{invalid_argument, IntoPyResult};
use crate::machine::PyMachine;
use crate::results::{value, PyLimits, PyWorkspaceReport};

/// A pose's membership of the workspace, for `apply`.
struct Inside(bool);

impl Output for Inside {
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pyo3::types::PyBool::new(py, self.0).to_owned().into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<bool> = items.into_iter().map(|i| i.0).collect();
        Ok(PyArray1::from_vec(py, v).into_any())
    }
}

fn pairs<'py>(py: Python<'py>, a: &[[f64; 2]; 6]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = a.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([6, 2])?.into_any())
}

fn report_out(py: Python<'_>, r: &WorkspaceReport) -> PyResult<PyWorkspaceReport> {
    let (reason, strut) = match r.violation {
        None => (py.None(), py.None()),
        Some((limit, strut)) => (value(py, limit.as_str())?, value(py, strut)?),
    };
    Ok(PyWorkspaceReport {
        in_workspace: value(py, r.inside())?,
        reason,
        strut,
        lengths: PyArray1::from_slice(py, &r.lengths).into_any().unbind(),
        stroke_margin: value(py, r.stroke_margin)?,
        cone_angles: pairs(py, &r.cone_angles)?.unbind(),
        cone_margin: value(py, r.cone_margin)?,
        u_angles: pairs(py, &r.u_angles)?.unbind(),
        u_margin: value(py, r.u_margin)?,
        cond_j1inv: value(py, r.cond_j1inv)?,
        cond_margin: value(py, r.cond_margin)?,
        formulation_margin: value(py, r.formulation_margin)?,
    })
}

#[pymethods]
impl PyMachine {
    /// Whether the pose q (m, rad; (6,) → bool, or (N, 6) → (N,) bool with the GIL
    /// released) is inside the workspace: every strut within the stroke, every joint within
    /// the `[limits]` table (spherical cones, U-joint ranges), J1⁻¹ no worse conditioned than
    /// `limits.cond_j1inv_max` (default 1e8), and off the angle convention's singular set.
    /// `workspace_report` says which limit and by how much.
    #[pyo3(signature = (q, *, threads = 1))]
    fn in_workspace<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        threads: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ws = Workspace::new(&self.inner).py_err(py)?;
        apply(py, [(q, "q")], thread_count(py, threads)?, |[q]| {
            match ws.report(q) {
                Ok(r) => Ok(Inside(r.inside())),
                // A bad input is an error; a pose that cannot be evaluated is outside.
                Err(e @ hexa_core::HexaError::NonFinite { .. }) => Err(e),
                Err(_) => Ok(Inside(false)),
            }
        })
    }

    /// The workspace check of one pose q (6,), a `WorkspaceReport`: `in_workspace` (bool),
    /// `reason` (None, or the first limit broken: "stroke", "spherical_cone", "u_joint",
    /// "conditioning", "formulation"), `strut` (its 0-based index, or None), `lengths` (6,)
    /// m, `stroke_margin` (m), `cone_angles` (6, 2) rad (base, platform; NaN at a U joint),
    /// `cone_margin` (rad), `u_angles` (6, 2) rad (turn about u_i, tilt; NaN for S–S
    /// struts), `u_margin` (rad), `cond_j1inv`, `cond_margin` (decades, log10 of the limit
    /// over the condition number), `formulation_margin` (|det T| − 1e-6). Margins are
    /// negative beyond their limit and infinite where the machine sets none. Joint angles
    /// are measured from home, where every joint is at the centre of its range.
    fn workspace_report<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<PyWorkspaceReport> {
        let q = Vector6::from(crate::convert::one_row::<6>(
            q,
            "q",
            "workspace_report takes one pose (in_workspace takes a batch)",
        )?);
        let r = report(&self.inner, &q).py_err(py)?;
        report_out(py, &r)
    }

    /// The workspace on a plane through `center` (default: home's position) at a fixed
    /// orientation (`angles`, default home's): a grid of n × n points spanning ±half_width
    /// (m; default half the base's radius, the largest distance of a base joint from their
    /// centroid) along two world axes (`plane`: "xy", "xz" or "yz"). Returns a dict: `u`, `v` (n,)
    /// the grid's coordinates along the plane's first and second axes (m), `inside` (n, n)
    /// bool (row k is v[k]), `cond_j1inv` (n, n) (NaN where the pose cannot be evaluated),
    /// `reason` (n, n) int codes (0 inside, 1 stroke, 2 spherical cone, 3 U joint,
    /// 4 conditioning, 5 formulation, 6 not evaluable). Computed with the GIL released, in
    /// bands of rows; `progress`, a callable, is called with the fraction done between them.
    #[pyo3(signature = (plane = "xy", half_width = None, n = 101, center = None, angles = None, progress = None))]
    fn workspace_slice<'py>(
        &self,
        py: Python<'py>,
        plane: &str,
        half_width: Option<f64>,
        n: usize,
        center: Option<[f64; 3]>,
        angles: Option<[f64; 3]>,
        progress: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (a, b) = match plane {
            "xy" => (0, 1),
            "xz" => (0, 2),
            "yz" => (1, 2),
            other => {
                return Err(invalid_argument(
                    py,
                    "plane",
                    format!("expected \"xy\", \"xz\" or \"yz\", got {other:?}"),
                ))
            }
        };
        let m = &self.inner;
        let home = *m.home();
        let c = center
            .map(Vector3::from)
            .unwrap_or_else(|| home.fixed_rows::<3>(0).into_owned());
        let ang = angles
            .map(Vector3::from)
            .unwrap_or_else(|| home.fixed_rows::<3>(3).into_owned());
        let half_width = half_width.unwrap_or_else(|| half_base_radius(m));
        // The grid's shape first, then the pose, said as every other argument's non-finite
        // element is (the core checks them all again).
        check_slice((a, b), half_width, n).py_err(py)?;
        for (name, v) in [("center", &c), ("angles", &ang)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(crate::errors::non_finite(py, name, None, k, v[k]));
            }
        }
        let progress = progress.map(|p| p.clone().unbind());
        let mut raised: Option<PyErr> = None;
        let out = py.detach(|| {
            slice(m, (a, b), half_width, n, &c, &ang, &mut |f| {
                Python::attach(|py| {
                    let r = py.check_signals().and_then(|()| {
                        progress
                            .as_ref()
                            .map_or(Ok(()), |p| p.bind(py).call1((f,)).map(drop))
                    });
                    match r {
                        Ok(()) => ControlFlow::Continue(()),
                        Err(e) => {
                            raised = Some(e);
                            ControlFlow::Break(())
                        }
                    }
                })
            })
        });
        if let Some(e) = raised {
            return Err(e);
        }
        let s = out.py_err(py)?;
        let d = PyDict::new(py);
        let axes = ["X", "Y", "Z"];
        d.set_item("plane", (axes[a], axes[b]))?;
        d.set_item("u", PyArray1::from_vec(py, s.u))?;
        d.set_item("v", PyArray1::from_vec(py, s.v))?;
        d.set_item("inside", PyArray1::from_vec(py, s.inside).reshape([n, n])?)?;
        d.set_item(
            "cond_j1inv",
            PyArray1::from_vec(py, s.cond_j1inv).reshape([n, n])?,
        )?;
        let reason: Vec<i64> = s.reason.into_iter().map(i64::from).collect();
        d.set_item("reason", PyArray1::from_vec(py, reason).reshape([n, n])?)?;
        Ok(d)
    }

    /// The reachable range (lo, hi), rad, of a rotation by an angle about the world axis
    /// `axis` (3,) from the orientation of q (6,), at q's position: lo ≤ 0 ≤ hi, each edge
    /// found by steps of `step` up to `max_angle` and bisection to 1e-9 rad (`axis` need not
    /// be a unit vector: it is normalised). None when q is outside the workspace.
    #[pyo3(signature = (q, axis, max_angle = std::f64::consts::PI, step = 0.02), text_signature = "($self, q, axis, max_angle=3.141592653589793, step=0.02)")]
    fn rotation_range<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        axis: &Bound<'py, PyAny>,
        max_angle: f64,
        step: f64,
    ) -> PyResult<Option<(f64, f64)>> {
        let hint = "rotation_range takes one pose and one axis";
        let q = crate::convert::one_row::<6>(q, "q", hint)?;
        let axis = crate::convert::one_row::<3>(axis, "axis", hint)?;
        let ax = Vector3::from(axis);
        if !(ax.norm() > 0.0 && ax.iter().all(|x| x.is_finite())) {
            return Err(invalid_argument(
                py,
                "axis",
                format!("must be a finite non-zero vector, got {axis:?}"),
            ));
        }
        if !(step > 0.0 && max_angle > 0.0 && step.is_finite() && max_angle.is_finite()) {
            return Err(invalid_argument(
                py,
                "step",
                format!(
                    "step and max_angle must be positive and finite, got {step} and {max_angle}"
                ),
            ));
        }
        let q = Vector6::from(q);
        let m = &self.inner;
        py.detach(|| rotation_range(m, &q, &ax, max_angle, step))
            .py_err(py)
    }

    /// The `[limits]` table, a `Limits` (`spherical_cone`, `u_base`, `u_platform`,
    /// `cond_j1inv_max`, each None where the table does not set it), or None without it.
    #[getter]
    fn limits(&self, py: Python<'_>) -> PyResult<Option<PyLimits>> {
        let Some(l) = self.inner.limits() else {
            return Ok(None);
        };
        let ranges = |r: Option<[[f64; 2]; 2]>| {
            r.map(|r| value(py, r.map(|x| x.to_vec()).to_vec()))
                .transpose()
        };
        Ok(Some(PyLimits {
            spherical_cone: l.spherical_cone.map(|c| value(py, c)).transpose()?,
            u_base: ranges(l.u_base)?,
            u_platform: ranges(l.u_platform)?,
            cond_j1inv_max: l.cond_j1inv_max.map(|c| value(py, c)).transpose()?,
        }))
    }
}
