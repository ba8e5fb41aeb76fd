use super::*;

fn has_number(line: &str) -> bool {
    line.split('|').skip(2).flat_map(str::split_whitespace).any(|tok| {
        tok.trim_matches(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
            .parse::<f64>()
            .is_ok_and(f64::is_finite)
    })
}

/// The quick study's core on tiny inputs: every section is there, with tables of finite numbers.
#[test]
fn tiny_study_fills_every_section() {
    let cfg = Config::tiny();
    let dir = std::env::temp_dir().join(format!("relief-trade-test-{}", std::process::id()));
    let study = run(&cfg, &dir, "test").expect("the study runs");
    let text = std::fs::read_to_string(dir.join("REPORT.md")).expect("report written");
    for s in ["## Closing table", "## Height to normal", "## Parallax", "## Parallax on curved surfaces", "## Tangents", "## Horizon", "## Rendered images"] {
        let at = text.find(s).unwrap_or_else(|| panic!("section {s} missing"));
        // Every measured section has a table row with a number before the next section.
        // Rendered images has numbers wherever an adapter exists (lavapipe in CI).
        if s != "## Rendered images" || study.render.adapter.is_some() {
            let body = &text[at + s.len()..];
            let body = &body[..body.find("\n## ").unwrap_or(body.len())];
            assert!(body.lines().any(|l| l.starts_with('|') && has_number(l)), "section {s} has no numbers:\n{body}");
        }
    }
    for c in charts(&study) {
        let png = std::fs::read(dir.join(&c.file)).expect("chart written");
        assert!(png.len() > 1000 && png.starts_with(b"\x89PNG"), "{} is not a PNG", c.file);
    }
    // Measurements are real: the exact-capable techniques beat plain offset mapping at 70 degrees.
    let at = study.parallax.at_angle(70.0);
    let by = |label: &str| at.iter().find(|a| study.parallax.settings[a.setting].label == label).expect(label).clone();
    assert!(by("maxmip 128").mean_texels < by("offset").mean_texels);
    assert!(by("steep 32").samples > by("offset").samples);
    assert!(study.normal.iter().all(|r| r.rms_deg.is_finite() && r.mpix_per_s > 0.0));
    assert!(study.horizon.rows.iter().all(|r| (0.0..=1.0).contains(&r.mismatch) && r.bake_ms > 0.0));
    if study.render.adapter.is_some() {
        // Every technique rendered; exact tracing beats flat normal mapping against the truth.
        let r = &study.render;
        // `none` draws the bare mesh and is not scored.
        assert_eq!(r.rows.len(), relief_render::Technique::ALL.len() - 1, "{:?}", r.skipped);
        assert!(r.covered > 0 && r.rows.iter().all(|x| x.flip_mean.is_finite() && x.frame_ms > 0.0));
        let by = |name: &str| r.rows.iter().find(|x| x.technique == name).expect(name).flip_mean;
        assert!(by("maxmip") < by("normal"), "maxmip {} vs normal {}", by("maxmip"), by("normal"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn presets_resolve_per_angle() {
    let s = parallax::presets();
    let godot = s.iter().find(|s| s.label.starts_with("Godot")).unwrap();
    let (t, scale) = godot.at(0.5);
    assert_eq!(t, relief_parallax::Technique::Occlusion { min_layers: 8, max_layers: 32 });
    assert!((scale - 0.5).abs() < 1e-6);
    let hdrp = s.iter().find(|s| s.label.starts_with("HDRP")).unwrap();
    // Head on: 5 layers; at 60 degrees acos(0.5) / 90 = 2/3 of the way to 15: 11.67 -> 12.
    assert_eq!(hdrp.at(1.0).0, relief_parallax::Technique::Secant { min_layers: 5, max_layers: 5, secant_steps: 3 });
    assert_eq!(hdrp.at(0.5).0, relief_parallax::Technique::Secant { min_layers: 12, max_layers: 12, secant_steps: 3 });
}
