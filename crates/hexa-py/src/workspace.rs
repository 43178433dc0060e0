//! The workspace as methods of `hexapod.Machine`: `in_workspace`, `workspace_report`,
//! `workspace_slice` and `rotation_range`.

use hexa_core::workspace::{report, rotation_range, Workspace, WorkspaceReport};
use hexa_core::{Vector3, Vector6};
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{apply, Output};
use crate::errors::{invalid_argument, to_pyerr};
use crate::machine::PyMachine;

/// Half the base's radius (the largest distance of a base joint from their centroid), m:
/// the default half width of a workspace slice, as of `hexapod workspace`.
fn half_base_radius(m: &hexa_core::Machine) -> f64 {
    let b = m.base_points();
    let centre = b.iter().fold(Vector3::zeros(), |s, p| s + p) / b.len() as f64;
    0.5 * b.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max)
}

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

fn report_dict<'py>(py: Python<'py>, r: &WorkspaceReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("in_workspace", r.inside())?;
    match r.violation {
        None => {
            d.set_item("reason", py.None())?;
            d.set_item("strut", py.None())?;
        }
        Some((limit, strut)) => {
            d.set_item("reason", limit.as_str())?;
            d.set_item("strut", strut)?;
        }
    }
    d.set_item("lengths", PyArray1::from_slice(py, &r.lengths))?;
    d.set_item("stroke_margin", r.stroke_margin)?;
    d.set_item("cone_angles", pairs(py, &r.cone_angles)?)?;
    d.set_item("cone_margin", r.cone_margin)?;
    d.set_item("u_angles", pairs(py, &r.u_angles)?)?;
    d.set_item("u_margin", r.u_margin)?;
    d.set_item("cond_j1inv", r.cond_j1inv)?;
    d.set_item("cond_margin", r.cond_margin)?;
    d.set_item("formulation_margin", r.formulation_margin)?;
    Ok(d)
}

#[pymethods]
impl PyMachine {
    /// Whether the pose q (m, rad; (6,) → bool, or (N, 6) → (N,) bool with the GIL
    /// released) is inside the workspace: every strut within the stroke, every joint within
    /// the `[limits]` table (spherical cones, U-joint ranges), J1⁻¹ no worse conditioned than
    /// `limits.cond_j1inv_max` (default 1e8), and off the angle convention's singular set.
    /// `workspace_report` says which limit and by how much.
    fn in_workspace<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ws = Workspace::new(&self.inner).map_err(|e| to_pyerr(py, e, None))?;
        apply(py, [(q, "q")], |[q]| match ws.report(q) {
            Ok(r) => Ok(Inside(r.inside())),
            // A bad input is an error; a pose that cannot be evaluated is outside.
            Err(e @ hexa_core::HexaError::NonFinite { .. }) => Err(e),
            Err(_) => Ok(Inside(false)),
        })
    }

    /// The workspace check of one pose q (6,), as a dict: `in_workspace` (bool), `reason`
    /// (None, or the first limit broken: "stroke", "spherical_cone", "u_joint",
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
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = Vector6::from(crate::convert::one_row::<6>(
            q,
            "q",
            "workspace_report takes one pose (in_workspace takes a batch)",
        )?);
        let r = report(&self.inner, &q).map_err(|e| to_pyerr(py, e, None))?;
        report_dict(py, &r)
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
        let half_width = half_width.unwrap_or_else(|| half_base_radius(&self.inner));
        if !(half_width > 0.0 && half_width.is_finite()) {
            return Err(invalid_argument(
                py,
                "half_width",
                format!("must be a positive finite number, got {half_width}"),
            ));
        }
        if !(2..=2001).contains(&n) {
            return Err(invalid_argument(
                py,
                "n",
                format!("must be 2 to 2001, got {n}"),
            ));
        }
        let m = &self.inner;
        let home = *m.home();
        let c = center
            .map(Vector3::from)
            .unwrap_or_else(|| home.fixed_rows::<3>(0).into_owned());
        let ang = angles
            .map(Vector3::from)
            .unwrap_or_else(|| home.fixed_rows::<3>(3).into_owned());
        for (name, v) in [("center", &c), ("angles", &ang)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(crate::errors::non_finite(py, name, None, k, v[k]));
            }
        }
        let ws = Workspace::new(m).map_err(|e| to_pyerr(py, e, None))?;
        let grid: Vec<f64> = (0..n)
            .map(|k| -half_width + 2.0 * half_width * k as f64 / (n - 1) as f64)
            .collect();
        let mut inside = Vec::with_capacity(n * n);
        let mut cond = Vec::with_capacity(n * n);
        let mut reason = Vec::with_capacity(n * n);
        let band = (20_000 / n).max(1);
        for rows in grid.chunks(band) {
            py.detach(|| {
                for &v in rows {
                    for &u in &grid {
                        let mut q = Vector6::new(c.x, c.y, c.z, ang.x, ang.y, ang.z);
                        q[a] += u;
                        q[b] += v;
                        match ws.report(&q) {
                            Ok(r) => {
                                inside.push(r.inside());
                                cond.push(r.cond_j1inv);
                                reason.push(match r.violation {
                                    None => 0i64,
                                    Some((l, _)) => 1 + l as i64,
                                });
                            }
                            Err(_) => {
                                inside.push(false);
                                cond.push(f64::NAN);
                                reason.push(6);
                            }
                        }
                    }
                }
            });
            py.check_signals()?;
            if let Some(p) = progress {
                p.call1((inside.len() as f64 / (n * n) as f64,))?;
            }
        }
        let d = PyDict::new(py);
        let axes = ["X", "Y", "Z"];
        d.set_item("plane", (axes[a], axes[b]))?;
        d.set_item(
            "u",
            PyArray1::from_vec(py, grid.iter().map(|g| c[a] + g).collect()),
        )?;
        d.set_item(
            "v",
            PyArray1::from_vec(py, grid.iter().map(|g| c[b] + g).collect()),
        )?;
        d.set_item("inside", PyArray1::from_vec(py, inside).reshape([n, n])?)?;
        d.set_item("cond_j1inv", PyArray1::from_vec(py, cond).reshape([n, n])?)?;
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
            .map_err(|e| to_pyerr(py, e, None))
    }

    /// The `[limits]` table as a dict (`spherical_cone`, `u_base`, `u_platform`,
    /// `cond_j1inv_max`, each present only if set), or None without it.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.inner.limits() {
            None => Ok(None),
            Some(l) => {
                let d = PyDict::new(py);
                if let Some(c) = l.spherical_cone {
                    d.set_item("spherical_cone", c)?;
                }
                if let Some(r) = l.u_base {
                    d.set_item("u_base", r.map(|x| x.to_vec()).to_vec())?;
                }
                if let Some(r) = l.u_platform {
                    d.set_item("u_platform", r.map(|x| x.to_vec()).to_vec())?;
                }
                if let Some(c) = l.cond_j1inv_max {
                    d.set_item("cond_j1inv_max", c)?;
                }
                Ok(Some(d.into_any()))
            }
        }
    }
}
