//! poe_py: the Python binding of poe (module `poe_py._poe`, re-exported by the `poe_py`
//! package). It converts NumPy arrays to and from the library's types and maps errors; all
//! math lives in poe-core and poe-ik.
//!
//! One file per area: [`robot`] (the `Robot` class: model, kinematics, dynamics, IK calls),
//! [`ik`] (IK results and options), [`plan`] (`plan()`, `simulate()`, `Plan` and the option classes), [`trajectory`] (time
//! scalings and point-to-point trajectories), [`lie`] (SO(3)/SE(3) functions), [`mr`] (Modern Robotics' functions for
//! `poe_py.mr`), [`convert`]
//! (arrays, shapes, the rayon batch driver) and [`errors`] (the exception hierarchy).

mod batch;
mod convert;
mod errors;
mod ik;
mod lie;
mod mr;
mod plan;
mod robot;
mod trajectory;

use pyo3::prelude::*;

/// Native module of poe_py; import `poe_py` instead.
#[pymodule]
fn _poe(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<ik::IkResult>()?;
    m.add_class::<ik::IkBatchResult>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<plan::NrOptions>()?;
    m.add_class::<plan::SiPoeOptions>()?;
    m.add_class::<plan::CsaOptions>()?;
    m.add_class::<plan::DqnIkOptions>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(plan::retime, m)?)?;
    m.add_function(wrap_pyfunction!(plan::view, m)?)?;
    m.add_function(wrap_pyfunction!(plan::set_max_input_mib, m)?)?;
    lie::register(m)?;
    trajectory::register(m)?;
    mr::register(m)?;
    batch::register(m)?;
    m.add("MAX_DOF", poe_core::MAX_DOF)?;
    m.add("MAX_BATCH_ROWS", convert::MAX_BATCH_ROWS)?;
    m.add("MAX_BATCH_BYTES", convert::MAX_BATCH_BYTES)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
