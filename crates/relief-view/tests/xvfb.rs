//! End to end, as a person would use it: open the viewer on a virtual X display (Xvfb), press
//! keys to switch technique, take a screenshot of the window, and check it against the headless
//! render of the same view with FLIP.
//!
//! This test binary has its own `main` (`harness = false`) and is also the viewer it starts: run
//! with `RELIEF_VIEW_CHILD_SCENE` set, it opens [`relief_view::run`] on that scene instead of
//! testing. Without `Xvfb` on PATH (Debian package `xvfb`) or without a graphics adapter the
//! window test prints a `SKIP` line and passes (fails under `RELIEF_REQUIRE_GPU=1`, as in CI); the
//! no-display test always runs.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use relief_render::{RenderError, Renderer, RendererOptions, RgbaImage};
use relief_render::Technique;
use relief_scene::{Cache, Plan, Scene};
use x11rb::connection::Connection;
use x11rb::protocol::xproto::{AtomEnum, ConfigureWindowAux, ConnectionExt as _, ImageFormat, InputFocus};
use x11rb::protocol::xtest::ConnectionExt as _;

const CHILD_SCENE: &str = "RELIEF_VIEW_CHILD_SCENE";
const CHILD_CACHE: &str = "RELIEF_VIEW_CHILD_CACHE";
const CHILD_SHOTS: &str = "RELIEF_VIEW_CHILD_SHOTS";
/// Set (to anything) when the child's scene file is a glTF model to draw with its own materials.
const CHILD_MODEL: &str = "RELIEF_VIEW_CHILD_MODEL";
/// The window's size: small, so that the software rasteriser keeps the test quick.
const SIZE: (u32, u32) = (256, 256);
/// The largest FLIP mean accepted between the window and the headless render of the same view.
/// Both come from the same renderer, adapter, pipeline and sRGB encoding, so they should agree to
/// the code value; measured: 0 (pixel-identical) on lavapipe. The bound leaves room for a
/// presentation path that rounds differently, and is far below the error of a wrong technique
/// (measured 0.09 for normal mapping against POM on this grazing brick wall).
const FLIP_MEAN_MAX: f32 = 0.005;
/// How long the viewer may take to show a setting (bakes and pipelines on a slow software
/// rasteriser, debug build, shared machine). Only a bound against a hang, not a speed check.
const PATIENCE: Duration = Duration::from_secs(240);

/// A grazing brick wall (the demo's, shown with plain normal mapping): parallax techniques differ
/// from plain normal mapping at a glance.
fn scene_text() -> String {
    relief_scene::demo::bricks("normal", "")
}

fn main() {
    if let Some(scene) = std::env::var_os(CHILD_SCENE) {
        child(Path::new(&scene));
    }
    let tests: [(&str, fn()); 3] = [
        ("without a display the viewer says so in one line", no_display_is_one_line),
        ("the window under Xvfb shows the headless render after key presses", window_matches_headless_render),
        ("a model in the window shows each part in its own material", model_parts_keep_their_materials),
    ];
    for (name, test) in tests {
        eprintln!("test {name} ...");
        test();
        eprintln!("test {name} ... ok");
    }
}

/// The viewer itself, as `relief view` runs it.
fn child(scene: &Path) -> ! {
    let model = std::env::var_os(CHILD_MODEL).map(|_| relief_scene::Model::load(scene).expect("the model loads"));
    let loaded = match &model {
        Some(m) => Ok(Scene { model_materials: Some(Vec::new()), ..m.scene.clone() }),
        None => Scene::load(scene),
    };
    let loaded = match loaded {
        Ok(s) => s,
        Err(e) => {
            eprintln!("relief: {e}");
            std::process::exit(1);
        }
    };
    let mut options = relief_view::ViewOptions::new(loaded, "xvfb.toml");
    options.model = model;
    options.size = Some(SIZE);
    if let Some(c) = std::env::var_os(CHILD_CACHE) {
        options.cache = Cache::new(PathBuf::from(c));
    }
    if let Some(s) = std::env::var_os(CHILD_SHOTS) {
        options.screenshots = PathBuf::from(s);
    }
    match relief_view::run(options) {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("relief: {e}");
            std::process::exit(1);
        }
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-view-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

fn no_display_is_one_line() {
    let dir = scratch("nodisplay");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text()).unwrap();
    let out = Command::new(std::env::current_exe().unwrap())
        .env(CHILD_SCENE, &scene)
        .env(CHILD_CACHE, dir.join("cache"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run the viewer");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "exit status; stderr: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(stderr.starts_with("relief: no display: DISPLAY is not set"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Kills the process when dropped, whatever path the test takes.
struct Reaper(Child, &'static str);

impl Drop for Reaper {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
        eprintln!("  stopped {}", self.1);
    }
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(program).is_file()))
}

/// Starts Xvfb on a display number it picks itself (`-displayfd`), so parallel runs never clash.
fn start_xvfb() -> (Reaper, String) {
    let (w, h) = (SIZE.0 + 64, SIZE.1 + 64);
    let mut child = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", &format!("{w}x{h}x24"), "-nolisten", "tcp"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start Xvfb");
    let mut stdout = child.stdout.take().expect("Xvfb's stdout");
    let reaper = Reaper(child, "Xvfb");
    let mut number = String::new();
    let mut byte = [0u8; 1];
    while stdout.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
        number.push(char::from(byte[0]));
    }
    assert!(!number.trim().is_empty(), "Xvfb did not report its display number");
    (reaper, format!(":{}", number.trim()))
}

/// Lines the viewer prints, forwarded to a channel (and echoed for the log).
fn lines_of(child: &mut Child) -> mpsc::Receiver<String> {
    let out = child.stdout.take().expect("viewer stdout");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            eprintln!("  viewer: {line}");
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

fn wait_for(rx: &mpsc::Receiver<String>, viewer: &mut Reaper, want: &str) -> String {
    let end = Instant::now() + PATIENCE;
    loop {
        let left = end.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left.min(Duration::from_secs(1))) {
            Ok(line) if line.contains(want) => return line,
            Ok(_) => {}
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Ok(Some(status)) = viewer.0.try_wait() {
                    panic!("the viewer exited ({status}) before printing `{want}`");
                }
                assert!(Instant::now() < end, "the viewer did not print `{want}` within {PATIENCE:?}");
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the viewer closed its output before `{want}`"),
        }
    }
}

/// A window's title (`_NET_WM_NAME`, else `WM_NAME`).
fn title(conn: &impl Connection, window: u32) -> Option<String> {
    let net_name = conn.intern_atom(false, b"_NET_WM_NAME").ok()?.reply().ok()?.atom;
    let utf8 = conn.intern_atom(false, b"UTF8_STRING").ok()?.reply().ok()?.atom;
    [(net_name, utf8), (AtomEnum::WM_NAME.into(), AtomEnum::STRING.into())].iter().find_map(|&(prop, ty)| {
        let r = conn.get_property(false, window, prop, ty, 0, 1024).ok()?.reply().ok()?;
        (!r.value.is_empty()).then(|| String::from_utf8_lossy(&r.value).into_owned())
    })
}

/// The top-level window whose title starts with `relief view`.
fn find_window(conn: &impl Connection, root: u32) -> Option<u32> {
    let tree = conn.query_tree(root).ok()?.reply().ok()?;
    tree.children.into_iter().find(|&w| title(conn, w).is_some_and(|t| t.starts_with("relief view")))
}

/// Waits until the window's title contains `want` (the title follows the shown setting).
fn wait_for_title(conn: &impl Connection, window: u32, want: &str) -> String {
    let end = Instant::now() + PATIENCE;
    loop {
        let t = title(conn, window).unwrap_or_default();
        if t.contains(want) {
            return t;
        }
        assert!(Instant::now() < end, "the title `{t}` never showed `{want}`");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Presses and releases the key that types `keysym`, through XTest.
fn press(conn: &impl Connection, root: u32, keysym: u32) {
    let setup = conn.setup();
    let (min, max) = (setup.min_keycode, setup.max_keycode);
    let map = conn.get_keyboard_mapping(min, max - min + 1).unwrap().reply().unwrap();
    let per = usize::from(map.keysyms_per_keycode);
    let code = map
        .keysyms
        .chunks(per)
        .position(|syms| syms.first() == Some(&keysym))
        .map(|i| min + i as u8)
        .unwrap_or_else(|| panic!("no keycode types keysym {keysym:#x}"));
    const KEY_PRESS: u8 = 2;
    const KEY_RELEASE: u8 = 3;
    conn.xtest_fake_input(KEY_PRESS, code, 0, root, 0, 0, 0).unwrap();
    conn.xtest_fake_input(KEY_RELEASE, code, 0, root, 0, 0, 0).unwrap();
    conn.flush().unwrap();
    std::thread::sleep(Duration::from_millis(30));
}

/// The window's pixels as RGBA, from X's 24-bit BGRX ZPixmap.
fn capture(conn: &impl Connection, window: u32, size: (u32, u32)) -> RgbaImage {
    let geo = conn.get_geometry(window).unwrap().reply().unwrap();
    assert_eq!((u32::from(geo.width), u32::from(geo.height)), size, "the window's size");
    let img = conn.get_image(ImageFormat::Z_PIXMAP, window, 0, 0, geo.width, geo.height, !0).unwrap().reply().unwrap();
    assert_eq!(img.depth, 24, "a 24-bit window");
    assert_eq!(img.data.len(), size.0 as usize * size.1 as usize * 4, "32 bits per pixel, no padding");
    let px = img.data.chunks_exact(4).flat_map(|p| [p[2], p[1], p[0], 255]).collect();
    RgbaImage::new(size.0, size.1, px).unwrap()
}

/// The window's contents once they stop changing (the software presenter may lag a frame).
fn settled(conn: &impl Connection, window: u32, size: (u32, u32)) -> RgbaImage {
    let mut shot = capture(conn, window, size);
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(150));
        let again = capture(conn, window, size);
        if again.as_bytes() == shot.as_bytes() {
            break;
        }
        shot = again;
    }
    shot
}

/// The top `rows` rows of a picture.
fn top(img: &RgbaImage, rows: u32) -> RgbaImage {
    let n = (img.width() * rows * 4) as usize;
    RgbaImage::new(img.width(), rows, img.as_bytes()[..n].to_vec()).unwrap()
}

/// The bottom `rows` rows of a picture.
fn bottom(img: &RgbaImage, rows: u32) -> RgbaImage {
    let n = (img.width() * rows * 4) as usize;
    let b = img.as_bytes();
    RgbaImage::new(img.width(), rows, b[b.len() - n..].to_vec()).unwrap()
}

fn flip_mean(reference: &RgbaImage, test: &RgbaImage) -> f32 {
    relief_testkit::Flip::compare(reference, test).unwrap_or_else(|e| panic!("{e}")).mean()
}

/// A PNG as a picture (relief-io keeps row 0 at the bottom; pictures start at the top).
fn read_png(path: &Path) -> RgbaImage {
    let r = relief_io::read_raster(path, &relief_io::Limits::default()).expect("read the screenshot");
    assert_eq!((r.width, r.height, r.channels), (SIZE.0, SIZE.1, 4));
    let row = r.width as usize * 4;
    let px = r.data.chunks_exact(row).rev().flatten().map(|&v| (v * 255.0).round() as u8).collect();
    RgbaImage::new(r.width, r.height, px).unwrap()
}

/// What `relief render` draws for the scene file with `technique`, at the window's size.
fn headless(renderer: &Renderer, file: &Path, cache: &Cache, technique: Technique, size: (u32, u32)) -> RgbaImage {
    render_scene(renderer, &Scene::load(file).unwrap().with_technique(technique).unwrap(), cache, size)
}

fn render_scene(renderer: &Renderer, scene: &Scene, cache: &Cache, size: (u32, u32)) -> RgbaImage {
    let scene = scene.clone();
    let plan = Plan::new(&scene, cache, relief_scene::Purpose::Render).unwrap();
    let run = relief_scene::execute(&plan, cache, &relief_scene::StageBakers, &mut |_, _| {}).unwrap();
    let prepared = relief_scene::render::prepare(&scene, &plan, 0, &run).unwrap();
    prepared.render(renderer, size.0, size.1).unwrap()
}

fn window_matches_headless_render() {
    if !on_path("Xvfb") {
        relief_testkit::skip("SKIP viewer under Xvfb: `Xvfb` is not on PATH (Debian: apt-get install xvfb); the window was not tested");
        return;
    }
    let renderer = match Renderer::new(&RendererOptions::default()) {
        Ok(r) => r,
        Err(e @ RenderError::NoAdapter { .. }) => {
            relief_testkit::skip(&format!("SKIP viewer under Xvfb: no graphics adapter ({e})"));
            return;
        }
        Err(e) => panic!("renderer: {e}"),
    };
    eprintln!("  headless reference on {}", renderer.adapter_info().summary());
    let dir = scratch("xvfb");
    let file = dir.join("bricks.toml");
    std::fs::write(&file, scene_text()).unwrap();
    let cache = Cache::new(dir.join("cache"));

    let (_xvfb, display) = start_xvfb();
    eprintln!("  Xvfb on {display}");
    let mut viewer = Reaper(
        Command::new(std::env::current_exe().unwrap())
            .env(CHILD_SCENE, &file)
            .env(CHILD_CACHE, cache.dir())
            .env(CHILD_SHOTS, &dir)
            .env("DISPLAY", &display)
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the viewer"),
        "the viewer",
    );
    let lines = lines_of(&mut viewer.0);
    wait_for(&lines, &mut viewer, "showing normal");

    let (conn, screen) = x11rb::connect(Some(&display)).expect("connect to Xvfb");
    let root = conn.setup().roots[screen].root;
    let window = find_window(&conn, root).expect("the viewer's window");
    conn.set_input_focus(InputFocus::PARENT, window, x11rb::CURRENT_TIME).unwrap();
    conn.flush().unwrap();
    let normal = headless(&renderer, &file, &cache, Technique::Normal, SIZE);
    let pom = headless(&renderer, &file, &cache, Technique::Occlusion, SIZE);

    // First as opened: the status line at the foot over the headless picture, which fills the
    // rest; the title names the technique.
    wait_for_title(&conn, window, "normal");
    let opened = settled(&conn, window, SIZE);
    let band = 16;
    let above = flip_mean(&top(&normal, SIZE.1 - band), &top(&opened, SIZE.1 - band));
    assert!(above <= FLIP_MEAN_MAX, "above the status line the window differs from the headless render: {above}");
    let texted = bottom(&opened, band).as_bytes().chunks_exact(4).zip(bottom(&normal, band).as_bytes().chunks_exact(4)).filter(|(a, b)| a != b).count();
    assert!(texted > 200, "the status line is drawn ({texted} pixels differ in the bottom {band} rows)");

    // Status line off, then none -> normal -> offset -> offset-limited -> steep -> pom.
    press(&conn, root, u32::from(b'o'));
    for _ in 0..4 {
        press(&conn, root, u32::from(b't'));
    }
    let shown = wait_for(&lines, &mut viewer, "showing pom");
    assert!(shown.contains("overlay off"), "{shown}");
    wait_for_title(&conn, window, "pom 8-32");
    let shot = settled(&conn, window, SIZE);
    let right = flip_mean(&pom, &shot);
    let wrong = flip_mean(&normal, &shot);
    eprintln!("  FLIP mean: window vs headless pom {right:.5}, vs headless normal {wrong:.5}");
    if right > FLIP_MEAN_MAX || wrong <= 4.0 * right.max(FLIP_MEAN_MAX) {
        for (name, img) in [("window", &shot), ("pom", &pom), ("normal", &normal)] {
            let _ = img.write_png(&dir.join(format!("{name}.png")));
        }
        eprintln!("  pictures left in {}", dir.display());
    }
    assert!(right <= FLIP_MEAN_MAX, "the window differs from the headless POM render: FLIP mean {right}");
    assert!(
        wrong > 4.0 * right.max(FLIP_MEAN_MAX),
        "the wrong technique is not clearly worse ({wrong} vs {right}): the check could not fail"
    );

    // A screenshot key writes the same picture to a file.
    press(&conn, root, u32::from(b'c'));
    let saved = wait_for(&lines, &mut viewer, "saved ");
    let png = dir.join("relief-view-001.png");
    assert!(saved.contains("relief-view-001.png") && png.is_file(), "{saved}");
    let file_image = read_png(&png);
    let d = flip_mean(&pom, &file_image);
    assert!(d <= FLIP_MEAN_MAX, "the screenshot file differs from the view: FLIP mean {d}");

    // Resized: the next frame has the new size and is the headless render at that size.
    let small = (192, 160);
    conn.configure_window(window, &ConfigureWindowAux::new().width(small.0).height(small.1)).unwrap();
    conn.flush().unwrap();
    wait_for(&lines, &mut viewer, &format!("frame at {}x{}", small.0, small.1));
    let resized = settled(&conn, window, small);
    let d = flip_mean(&headless(&renderer, &file, &cache, Technique::Occlusion, small), &resized);
    assert!(d <= FLIP_MEAN_MAX, "after the resize the window differs from the headless render: FLIP mean {d}");

    // Hidden and shown again (X's minimise, without a window manager): drawn again, the same.
    conn.unmap_window(window).unwrap();
    conn.flush().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    conn.map_window(window).unwrap();
    conn.set_input_focus(InputFocus::PARENT, window, x11rb::CURRENT_TIME).unwrap();
    conn.flush().unwrap();
    let reference = headless(&renderer, &file, &cache, Technique::Occlusion, small);
    let end = Instant::now() + PATIENCE;
    let mut d = f32::INFINITY;
    while Instant::now() < end {
        d = flip_mean(&reference, &settled(&conn, window, small));
        if d <= FLIP_MEAN_MAX {
            break;
        }
    }
    assert!(d <= FLIP_MEAN_MAX, "after being shown again the window differs from the headless render: FLIP mean {d}");

    // Dragging with the left button orbits the camera: the picture changes; r puts the scene's
    // camera back, and with it the headless picture.
    let reference = headless(&renderer, &file, &cache, Technique::Occlusion, small);
    let at = conn.translate_coordinates(window, root, 0, 0).unwrap().reply().unwrap();
    let (x0, y0) = (at.dst_x + 96, at.dst_y + 80);
    const MOTION: u8 = 6;
    const BUTTON_PRESS: u8 = 4;
    const BUTTON_RELEASE: u8 = 5;
    conn.xtest_fake_input(MOTION, 0, 0, root, x0, y0, 0).unwrap();
    conn.xtest_fake_input(BUTTON_PRESS, 1, 0, root, 0, 0, 0).unwrap();
    for k in 1..=6 {
        conn.xtest_fake_input(MOTION, 0, 0, root, x0 + 8 * k, y0, 0).unwrap();
        conn.flush().unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    conn.xtest_fake_input(BUTTON_RELEASE, 1, 0, root, 0, 0, 0).unwrap();
    conn.flush().unwrap();
    let end = Instant::now() + PATIENCE;
    let mut turned = 0.0;
    while Instant::now() < end && turned <= 4.0 * FLIP_MEAN_MAX {
        turned = flip_mean(&reference, &settled(&conn, window, small));
    }
    assert!(turned > 4.0 * FLIP_MEAN_MAX, "dragging did not turn the view: FLIP mean {turned}");
    press(&conn, root, u32::from(b'r'));
    let end = Instant::now() + PATIENCE;
    let mut back = f32::INFINITY;
    while Instant::now() < end && back > FLIP_MEAN_MAX {
        back = flip_mean(&reference, &settled(&conn, window, small));
    }
    assert!(back <= FLIP_MEAN_MAX, "reset did not bring the scene's view back: FLIP mean {back}");

    // The rest of the techniques, each shown in turn, then horizon shadows and a larger
    // amplitude: both rebake in the background (horizon maps; normal, cone and pyramid maps
    // depend on the amplitude too) and the window ends up with the headless render of that setting.
    for name in ["relief", "secant", "cone", "relaxed-cone", "maxmip"] {
        press(&conn, root, u32::from(b't'));
        wait_for(&lines, &mut viewer, &format!("showing {name}"));
    }
    press(&conn, root, u32::from(b'h'));
    wait_for(&lines, &mut viewer, "horizon 8");
    press(&conn, root, u32::from(b'='));
    let shown = wait_for(&lines, &mut viewer, "amp 0.0625");
    assert!(shown.contains("showing maxmip") && shown.contains("horizon 8"), "{shown}");
    let mut rebaked = Scene::load(&file).unwrap().with_technique(Technique::MaxMip).unwrap();
    rebaked.shadows = relief_scene::Shadows::Horizon {
        directions: relief_view::state::HORIZON_DIRECTIONS,
        softness: relief_view::state::SHADOW_SOFTNESS,
        max_distance: None,
        azimuth_samples: 1,
    };
    rebaked.material.amplitude = 0.0625;
    let reference = render_scene(&renderer, &rebaked, &cache, small);
    let d = flip_mean(&reference, &settled(&conn, window, small));
    assert!(d <= FLIP_MEAN_MAX, "after the rebake the window differs from the headless render: FLIP mean {d}");

    // q closes the window cleanly: exit status 0.
    press(&conn, root, u32::from(b'q'));
    let end = Instant::now() + PATIENCE;
    let status = loop {
        if let Some(s) = viewer.0.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < end, "the viewer did not close");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "the viewer exited with {status}");
    drop(viewer);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two quads side by side, the left red, the right blue (each by its own material's factor).
fn red_and_blue(path: &Path) {
    use relief_io::gltf::json;
    let colour = |name: &str, c: [f32; 4]| json::Material {
        name: Some(name.into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(c),
            metallic_factor: json::material::StrengthFactor(0.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let f = relief_testkit::gltf::two_quads(colour("red", [1.0, 0.0, 0.0, 1.0]), colour("blue", [0.0, 0.0, 1.0, 1.0]), Vec::new());
    f.write(path).unwrap();
}

fn model_parts_keep_their_materials() {
    if !on_path("Xvfb") {
        relief_testkit::skip("SKIP model under Xvfb: `Xvfb` is not on PATH (Debian: apt-get install xvfb); the window was not tested");
        return;
    }
    let renderer = match Renderer::new(&RendererOptions::default()) {
        Ok(r) => r,
        Err(e @ RenderError::NoAdapter { .. }) => {
            relief_testkit::skip(&format!("SKIP model under Xvfb: no graphics adapter ({e})"));
            return;
        }
        Err(e) => panic!("renderer: {e}"),
    };
    let dir = scratch("xvfb-model");
    let file = dir.join("two.glb");
    red_and_blue(&file);
    let (_xvfb, display) = start_xvfb();
    let mut viewer = Reaper(
        Command::new(std::env::current_exe().unwrap())
            .env(CHILD_SCENE, &file)
            .env(CHILD_MODEL, "1")
            .env(CHILD_CACHE, dir.join("cache"))
            .env(CHILD_SHOTS, &dir)
            .env("DISPLAY", &display)
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the viewer"),
        "the viewer",
    );
    let lines = lines_of(&mut viewer.0);
    wait_for(&lines, &mut viewer, "showing none");
    let (conn, screen) = x11rb::connect(Some(&display)).expect("connect to Xvfb");
    let root = conn.setup().roots[screen].root;
    let window = find_window(&conn, root).expect("the viewer's window");
    let shot = settled(&conn, window, SIZE);
    let headless = relief_scene::Model::load(&file).unwrap().render(&renderer, SIZE.0, SIZE.1).unwrap();
    let band = 16;
    let d = flip_mean(&top(&headless, SIZE.1 - band), &top(&shot, SIZE.1 - band));
    // Each half in its own colour: one material for the whole model could not pass.
    let background = shot.pixel(0, 0);
    let mean = |img: &RgbaImage, xs: std::ops::Range<u32>| {
        let (mut r, mut b) = (0.0, 0.0);
        for y in 0..SIZE.1 - band {
            for x in xs.clone() {
                let p = img.pixel(x, y);
                if p != background {
                    r += f32::from(p[0]);
                    b += f32::from(p[2]);
                }
            }
        }
        (r, b)
    };
    let ((lr, lb), (rr, rb)) = (mean(&shot, 0..SIZE.0 * 2 / 5), mean(&shot, SIZE.0 * 3 / 5..SIZE.0));
    eprintln!("  model: FLIP mean window vs headless {d:.5}; left red/blue {:.2}, right blue/red {:.2}", lr / lb.max(1.0), rb / rr.max(1.0));
    assert!(d <= FLIP_MEAN_MAX, "the model's window differs from its headless render: FLIP mean {d}");
    assert!(lr > 3.0 * lb && rb > 3.0 * rr, "left ({lr}, {lb}) should be red, right ({rr}, {rb}) blue");
}
