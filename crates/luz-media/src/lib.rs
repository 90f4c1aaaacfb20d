//! Participating media and phase functions. Each model is one file; the two lists below are the
//! whole registries (`<medium type="…">` and `<phase type="…">`).
//!
//! A medium reads its phase function from a nested `<phase>` (isotropic when absent). Both kinds
//! are handed to the scene loader as `Arc`s inside [`luz_core::props::ObjectValue::Other`], so
//! that `<ref>` can share a medium between shapes and the sensor.

/// Media (`<medium>`).
pub mod media {
    use luz_core::medium::Medium;
    use std::sync::Arc;
    luz_core::plugin_registry! { "medium", Arc<dyn Medium>;
        homogeneous => ["homogeneous"],
    }
}

/// Phase functions (`<phase>`).
pub mod phases {
    use luz_core::medium::PhaseFunction;
    use std::sync::Arc;
    luz_core::plugin_registry! { "phase", Arc<dyn PhaseFunction>;
        isotropic => ["isotropic"],
        hg => ["hg"],
    }
}
