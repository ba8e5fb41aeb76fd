//! Any bytes as a height-map file (PNG, JPEG or OpenEXR) through `relief-io`'s reader and the
//! normal-map bake, as `relief normal` runs them: an error is fine, a panic, a hang, an
//! allocation past the limits or a non-finite normal is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;
use relief_field::{Edge, Surface};
use relief_io::{HeightRange, HeightReadOptions, Limits};
use relief_normal::{NormalOptions, Threads};

fuzz_target!(|data: &[u8]| {
    // The reader takes a path, so the input goes through a file, one per fuzzing process.
    let path = std::env::temp_dir().join(format!("relief-fuzz-height-{}", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    // Small limits keep each run fast and check that they hold.
    let limits = Limits { max_width: 512, max_height: 512, max_bytes: 512 * 512 * 16 };
    let range = match data.last().map(|b| b % 3) {
        Some(0) => HeightRange::Reject,
        Some(1) => HeightRange::Clamp,
        _ => HeightRange::Normalize,
    };
    let opts = HeightReadOptions { range, limits, ..Default::default() };
    let Ok(field) = relief_io::read_height(&path, &opts) else { return };
    assert!(field.width() <= 512 && field.height() <= 512, "the limits were not enforced");
    assert!(field.as_slice().iter().all(|h| (0.0..=1.0).contains(h)), "a height left [0, 1]");
    let Ok(surface) = Surface::new(field, 0.05, Edge::Wrap) else { return };
    let map = relief_normal::normal_map(&surface, &NormalOptions { threads: Threads::Single, ..Default::default() });
    assert!(map.as_slice().iter().all(|n| n.is_finite()), "a non-finite normal");
});
