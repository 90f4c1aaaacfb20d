//! luz-render: integrators, sensors, films, reconstruction filters, samplers, and the tile
//! renderer that drives them.

pub mod film;
pub mod image_io;
pub mod integrator;
pub mod lanes;
pub mod part;
pub mod renderer;
pub mod samples;
pub mod sensor;

/// Light transport algorithms.
pub mod integrators {
    use crate::integrator::Integrator;
    luz_core::plugin_registry! { "integrator", Box<dyn Integrator>;
        path => ["path"],
        direct => ["direct"],
        volpath => ["volpath"],
    }
}

/// Cameras. Each reads its `<film>` and `<sampler>` through [`crate::sensor::SensorDesc`].
pub mod sensors {
    use crate::sensor::SensorDesc;
    luz_core::plugin_registry! { "sensor", SensorDesc;
        perspective => ["perspective"],
        orthographic => ["orthographic"],
        thinlens => ["thinlens"],
    }
}

pub mod films {
    use crate::film::FilmSpec;
    luz_core::plugin_registry! { "film", FilmSpec;
        hdrfilm => ["hdrfilm"],
    }
}

pub mod rfilters {
    use crate::film::Rfilter;
    luz_core::plugin_registry! { "rfilter", Rfilter;
        box_filter => ["box"],
        tent => ["tent"],
        gaussian => ["gaussian"],
        mitchell => ["mitchell"],
        catmullrom => ["catmullrom"],
        lanczos => ["lanczos"],
    }

    /// Filters wider than a few pixels are almost certainly a unit mistake.
    fn check_radius(
        props: &luz_core::props::Props,
        name: &str,
        radius: f32,
    ) -> luz_core::props::Result<()> {
        if radius > 0.0 && radius <= 6.0 {
            Ok(())
        } else {
            Err(props.error(
                name,
                format!("gives a filter radius of {radius} pixels; it must be in (0, 6]"),
            ))
        }
    }
}

pub mod samplers {
    use crate::sensor::SamplerSpec;
    luz_core::plugin_registry! { "sampler", SamplerSpec;
        independent => ["independent"],
        stratified => ["stratified"],
        multijitter => ["multijitter"],
        orthogonal => ["orthogonal"],
        ldsampler => ["ldsampler"],
        sobol => ["sobol"],
    }
}
