//! `load_mesh_from_bytes` as a `.obj` file (default limits). The path is in a directory that
//! does not exist, so nothing outside the input is read.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("/nonexistent-crepuscular-fuzz/input.obj");
    let _ = crepuscular::scene::loaders::load_mesh_from_bytes(path, data);
});
