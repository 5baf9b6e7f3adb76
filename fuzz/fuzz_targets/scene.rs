//! The scene parser on arbitrary text. The scene path is in a directory that does not exist,
//! so relative mesh paths resolve to nothing; builtin shapes, absolute paths and every field
//! check are exercised.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let path = std::path::Path::new("/nonexistent-crepuscular-fuzz/scene.toml");
        let _ = crepuscular::scene::file::parse_scene(text, path);
    }
});
