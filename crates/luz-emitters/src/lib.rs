//! Emitter plugins. Each emitter is one file; this list is the whole registry.

use luz_core::emitter::Emitter;

luz_core::plugin_registry! { "emitter", Box<dyn Emitter>;
    area => ["area"],
    point => ["point"],
    constant => ["constant"],
    spot => ["spot"],
    directional => ["directional"],
    envmap => ["envmap"],
}
