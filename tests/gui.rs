//! The explorer without a window: shaders validated by naga (no GPU), panels driven through
//! egui (a slider change gives the right intent), and the default scene rendered offscreen on
//! the software adapter with its picture checked. A test that needs an adapter and finds none
//! fails: CI installs lavapipe (`mesa-vulkan-drivers`) for it.

use hcr_explorer::app::headless::Headless;
use hcr_explorer::app::{App, DesignChoice, Intent};
use hcr_explorer::render::{shader_source, LINE_WGSL, MESH_WGSL};
use hcr_explorer::study::Study;
use std::time::Duration;

#[test]
fn shaders_parse_and_validate_with_naga() {
    for (name, src) in [("mesh", MESH_WGSL), ("line", LINE_WGSL)] {
        let module = naga::front::wgsl::parse_str(&shader_source(src))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut v = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        );
        v.validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let entries: Vec<_> = module
            .entry_points
            .iter()
            .map(|e| e.name.as_str())
            .collect();
        assert!(
            entries.contains(&"vs_main") && entries.contains(&"fs_main"),
            "{name}: {entries:?}"
        );
    }
}

#[test]
fn the_rust_twins_of_the_gpu_structs_have_the_wgsl_sizes() {
    // Vertex: vec3 + vec3 + vec4 of f32 = 40 bytes; Uniforms: mat4 + 2 × vec4 = 96 bytes.
    assert_eq!(std::mem::size_of::<hcr_explorer::scene::Vertex>(), 40);
    assert_eq!(std::mem::size_of::<hcr_explorer::render::Uniforms>(), 96);
}

fn app(design: &str) -> App {
    App::new(
        Study::embedded_default().unwrap(),
        Some(design),
        3000.0,
        None,
    )
    .unwrap()
}

/// Runs the editor's harness until the Harris map asked for has come from its thread (at most
/// 20 s): it is there, and nothing is pending.
fn harris_arrives(h: &mut egui_kittest::Harness<'static, Driven>) {
    let start = std::time::Instant::now();
    while h.state().app.editor.harris_pending.is_some() && start.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(5));
        h.run();
    }
    assert!(h.state().app.editor.harris_pending.is_none());
    assert!(h.state().app.editor.harris.is_some());
}

/// The design editor's panel, drawn once: its intents applied to the app as the frame loop
/// does.
fn editor_pass(ctx: &egui::Context, a: &mut App) -> Vec<Intent> {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(400.0, 900.0),
        )),
        ..Default::default()
    };
    let names: Vec<String> = a.study.designs.iter().map(|d| d.name.clone()).collect();
    let mut intents = vec![];
    let mut out = ctx.run_ui(input, |ui| {
        intents =
            hcr_explorer::app::panels::editor_ui(&mut a.editor, &mut a.study.gearbox, &names, ui);
    });
    out.textures_delta.clear();
    for i in intents.iter().cloned() {
        let _ = a.apply(i);
    }
    intents
}

#[test]
fn editing_the_design_revalidates_it_and_keeps_the_last_valid_one() {
    let mut a = app("HCR");
    let ctx = egui::Context::default();
    // A first pass lays out and asks for nothing.
    assert!(editor_pass(&ctx, &mut a).is_empty());
    let eps_before = a.editor.geometry.as_ref().unwrap().contact_ratio;
    // A change of the pressure angle as a slider makes it: the geometry follows at once.
    a.editor.params.pressure_angle_deg = 20.0;
    let _ = a.apply(Intent::DesignEdited { restart: false });
    assert_ne!(
        a.editor.geometry.as_ref().unwrap().contact_ratio,
        eps_before
    );
    assert_eq!(a.editor.choice, DesignChoice::Custom);
    assert!(editor_pass(&ctx, &mut a).is_empty(), "no click, no intent");
    // A pointed tip shows an error and keeps the last valid design.
    let valid = a.editor.last_valid.clone();
    a.editor.params.addendum_coefficient = 2.0;
    a.editor.params.profile_shift = [1.4, -0.383];
    let _ = a.apply(Intent::DesignEdited { restart: true });
    assert!(
        a.editor
            .geometry
            .as_ref()
            .is_err_and(|e| e.contains("pointed") || e.contains("outside")),
        "{:?}",
        a.editor.geometry
    );
    assert_eq!(
        a.editor.last_valid.as_ref().map(|p| p.contact_ratio),
        valid.map(|p| p.contact_ratio)
    );
}

/// An app and the intents its panels asked for: a kittest harness's state.
struct Driven {
    app: App,
    intents: Vec<Intent>,
}

/// A kittest harness that draws the design editor of an app on `design` (and with `export` the
/// export panel under it) in a 420 × `height` window, applying each intent as the frame loop
/// does and keeping it for the test.
fn editor_harness(
    design: &str,
    height: f32,
    export: bool,
) -> egui_kittest::Harness<'static, Driven> {
    egui_kittest::Harness::builder()
        .with_size(egui::vec2(420.0, height))
        .build_ui_state(
            move |ui, s: &mut Driven| {
                let names: Vec<String> =
                    s.app.study.designs.iter().map(|d| d.name.clone()).collect();
                // As the frame loop: what the threads sent first (the Harris map).
                s.app.pump();
                let mut i = hcr_explorer::app::panels::editor_ui(
                    &mut s.app.editor,
                    &mut s.app.study.gearbox,
                    &names,
                    ui,
                );
                if export {
                    i.extend(hcr_explorer::app::panels::export_ui(&mut s.app.export, ui));
                }
                for intent in i {
                    s.intents.push(intent.clone());
                    let _ = s.app.apply(intent);
                }
            },
            Driven {
                app: app(design),
                intents: Vec::new(),
            },
        )
}

/// The design editor and the export panel driven as a user drives them, through egui_kittest
/// and the accessibility tree: the pressure-angle slider set to a new value asks for a restart,
/// makes the design a custom one, and changes the contact ratio the panel shows; the speed
/// slider asks for a restart at the new speed; a click on "Standard" selects that design by
/// its name; the export folder is picked by browsing.
#[test]
fn kittest_slider_changes_produce_the_restart_intents() {
    use egui_kittest::kittest::Queryable;
    let mut h = editor_harness("HCR", 1000.0, true);
    h.run();
    h.state_mut().intents.clear();
    let eps_before = h
        .state()
        .app
        .editor
        .geometry
        .as_ref()
        .unwrap()
        .contact_ratio;
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "pressure angle α")
        .set_value_accesskit(21.5);
    h.run();
    let s = h.state();
    assert!(
        s.intents.contains(&Intent::DesignEdited { restart: true }),
        "intents after the slider change: {:?}",
        s.intents
    );
    assert!((s.app.editor.params.pressure_angle_deg - 21.5).abs() < 1e-9);
    assert_eq!(s.app.editor.choice, DesignChoice::Custom);
    let eps_after = s.app.editor.geometry.as_ref().unwrap().contact_ratio;
    assert!(
        eps_after < eps_before - 0.05,
        "a larger pressure angle lowers the contact ratio: {eps_before} → {eps_after}"
    );
    // The read-out shows it.
    let _ = h.get_by_label_contains(&format!("contact ratio ε = {eps_after:.4}"));
    h.state_mut().intents.clear();
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "pinion speed")
        .set_value_accesskit(7000.0);
    h.run();
    assert!(h
        .state()
        .intents
        .contains(&Intent::RunEdited { restart: true }));
    assert!((h.state().app.editor.speed_rpm - 7000.0).abs() < 1e-9);
    h.state_mut().intents.clear();
    h.get_by_label("Standard").click();
    h.run();
    let standard = h
        .state()
        .app
        .study
        .designs
        .iter()
        .position(|d| d.name == "Standard")
        .unwrap();
    assert_eq!(h.state().app.editor.choice, DesignChoice::Study(standard));
    assert!(h.state().intents.contains(&Intent::SelectDesign(standard)));
    // The export folder is picked by browsing: open the picker, enter a subfolder, use it.
    let root = std::env::temp_dir().join(format!("hcr-picker-{}", std::process::id()));
    std::fs::create_dir_all(root.join("reports")).unwrap();
    let root = std::fs::canonicalize(&root).unwrap();
    h.state_mut().app.export.dir = root.clone();
    h.get_by_label("Choose…").click();
    h.run();
    h.get_by_label("reports/").click();
    h.run();
    h.get_by_label("Use this folder").click();
    h.run();
    assert_eq!(h.state().app.export.dir, root.join("reports"));
    assert!(
        h.state().app.export.folder_picker.is_none(),
        "the picker closes"
    );
}

/// Fraction of pixels in the rectangle [x0, x1) × [y0, y1) that satisfy `pred`.
fn share(
    px: &[u8],
    w: u32,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    pred: impl Fn([u8; 4]) -> bool,
) -> f64 {
    let mut n = 0;
    let mut hit = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = 4 * (y * w + x) as usize;
            n += 1;
            hit += usize::from(pred([px[i], px[i + 1], px[i + 2], px[i + 3]]));
        }
    }
    hit as f64 / n.max(1) as f64
}

/// `design` offscreen at `w` × `h`, settled with `live_ms` of live run. Fails (does not skip)
/// without an adapter: CI installs lavapipe.
fn settled(design: &str, w: u32, h: u32, live_ms: u64) -> Headless {
    let mut h = match Headless::new(app(design), w, h) {
        Ok(h) => h,
        Err(e) => {
            panic!("this test needs a graphics adapter (CI installs mesa-vulkan-drivers): {e:#}")
        }
    };
    assert!(
        h.settle(Duration::from_millis(live_ms), Duration::from_secs(240)),
        "steady state never arrived"
    );
    h
}

#[test]
fn the_default_scene_renders_offscreen_with_gears_teeth_and_the_line_of_action() {
    let mut h = settled("Standard", 1280, 800, 800);
    // The 3D view alone in the centre (the mesh close-up has its own test).
    h.app.view.closeup = hcr_explorer::app::CloseupMode::Off;
    h.frame();
    let px = h.pixels().unwrap();
    let w = 1280;
    // The 3D view (right of the 330-point panel, above the 330-point plots) holds the pinion
    // (orange), the gear (blue) and the dark line of action on the light panel colour, which is
    // also the view's background (egui's light theme).
    let view = (340, 10, 1270, 460);
    // Hues, not exact shades: orange is r > g > b with r well above b; blue has b well above r.
    let orange = |p: [u8; 4]| p[0] > p[1] && p[1] > p[2] && i32::from(p[0]) - i32::from(p[2]) > 60;
    let blue = |p: [u8; 4]| i32::from(p[2]) - i32::from(p[0]) > 40 && p[2] > p[1];
    let dark = |p: [u8; 4]| p[0] < 60 && p[1] < 60 && p[2] < 60;
    let light_bg = |p: [u8; 4]| p[0] > 235 && p[1] > 235 && p[2] > 235;
    // The default view frames the mesh: the two gears fill it, the line of action across.
    assert!(share(&px, w, view, orange) > 0.1, "pinion missing");
    assert!(share(&px, w, view, blue) > 0.1, "gear missing");
    assert!(
        share(&px, w, view, dark) > 0.001,
        "line of action and outlines missing"
    );
    // The whole gearbox: both gears small in the middle of the background.
    h.app
        .apply(Intent::Frame(hcr_explorer::app::Framing::Gearbox));
    h.frame();
    let whole = h.pixels().unwrap();
    assert!(share(&whole, w, view, light_bg) > 0.4, "background missing");
    assert!(share(&whole, w, view, orange) > 0.002, "pinion missing");
    assert!(share(&whole, w, view, blue) > 0.02, "gear missing");
    assert!(
        share(&whole, w, view, blue) < share(&px, w, view, blue) / 2.0,
        "the whole gearbox is seen from further away than the mesh"
    );
    // The parameter panel: mostly the light panel colour, with dark text on it.
    let panel = (0, 0, 320, 790);
    assert!(
        share(&px, w, panel, light_bg) > 0.6,
        "the parameter panel's background"
    );
    let text = |p: [u8; 4]| p[0] < 120 && p[1] < 120 && p[2] < 120;
    assert!(
        share(&px, w, panel, text) > 0.01,
        "the parameter panel's text"
    );
    // Teeth: along a column through the mesh (the line of centres runs across the view) the
    // colour alternates between the gear and the rest at every tooth.
    let mut transitions = 0;
    let mut last = None;
    for x in 340..1270 {
        last = None;
        let mut t = 0;
        for y in 20..450 {
            let i = 4 * (y * w + x) as usize;
            let b = blue([px[i], px[i + 1], px[i + 2], 255]);
            if last.is_some_and(|l| l != b) {
                t += 1;
            }
            last = Some(b);
        }
        transitions = transitions.max(t);
    }
    let _ = last;
    assert!(
        transitions >= 6,
        "no teeth on the gear outline ({transitions} transitions)"
    );
    assert!(h.samples() >= 1);
}

/// The HCR explorer at 640 × 480 offscreen, settled, then paused so that every picture of it is
/// the same scene. Fails (does not skip) without an adapter.
fn paused_hcr_640x480() -> Headless {
    let mut h = settled("HCR", 640, 480, 300);
    let _ = h.app.apply(Intent::SetRunning(false));
    for _ in 0..5 {
        h.frame();
        std::thread::sleep(Duration::from_millis(20));
    }
    h
}

#[test]
fn culling_back_faces_hides_nothing_that_is_seen_from_any_side() {
    // The 3D view draws only front faces (half the pixels to shade on a software rasteriser).
    // That is right only if every solid is closed and wound outwards: then a picture drawn
    // with both faces is the same picture. Compared from the front, from behind and from below.
    let mut h = paused_hcr_640x480();
    let framing = h
        .app
        .view
        .camera
        .expect("the first frame places the camera");
    let views = [
        ("front", framing),
        (
            "behind",
            hcr_explorer::render::OrbitCamera {
                yaw: framing.yaw + 3.0,
                ..framing
            },
        ),
        (
            "below",
            hcr_explorer::render::OrbitCamera {
                pitch: -1.2,
                ..framing
            },
        ),
    ];
    // The 3D view of a 640 × 480 window: right of the 330-point panel, above the plots.
    let view = (334, 4, 636, 146);
    for (name, cam) in views {
        let mut picture = |faces| {
            h.set_faces(faces);
            h.app.view.camera = Some(cam);
            h.pixels().unwrap()
        };
        let front = picture(hcr_explorer::render::Faces::Front);
        let both = picture(hcr_explorer::render::Faces::Both);
        let again = picture(hcr_explorer::render::Faces::Front);
        assert_eq!(front, again, "{name}: the paused scene is not still");
        let differs = |p: [u8; 4], q: [u8; 4]| (0..3).any(|c| p[c].abs_diff(q[c]) > 8);
        let (x0, y0, x1, y1) = view;
        let mut n = 0;
        let mut bad = 0;
        let mut solid = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = 4 * (y * 640 + x) as usize;
                let p = [front[i], front[i + 1], front[i + 2], 255];
                let q = [both[i], both[i + 1], both[i + 2], 255];
                n += 1;
                bad += usize::from(differs(p, q));
                solid += usize::from(p[0] < 235 || p[1] < 235 || p[2] < 235);
            }
        }
        assert!(
            solid as f64 > 0.05 * n as f64,
            "{name}: the view shows the gearbox ({solid} of {n})"
        );
        assert!(
            (bad as f64) < 0.002 * n as f64,
            "{name}: {bad} of {n} pixels change when back faces are drawn too"
        );
    }
}

#[test]
fn each_gear_face_covers_its_outline_exactly_once() {
    // The faces are fans per tooth plus the root gaps and an inner polygon: every triangle
    // must face +z (front) and their areas must add up to the outline's shoelace area, with no
    // triangle folded over another (a fold would add area).
    let a = app("HCR");
    let pair = a.editor.last_valid.clone().unwrap();
    let nodes: Vec<f64> = (0..=12).map(|i| f64::from(i) * 0.025).collect();
    let frame = hcr_explorer::runner::Frame {
        run_id: 1,
        t: 0.0,
        pinion_angle: 0.3,
        shaft_xy: [vec![[0.0, 0.0]; nodes.len()], vec![[0.0, 0.0]; nodes.len()]],
        node_z: [nodes.clone(), nodes.clone()],
        gear_twist: [0.0, 0.0],
        mesh_force: 0.0,
        contacts: vec![],
        contact: Default::default(),
    };
    let layout = hcr_explorer::runner::ModelLayout {
        gear_node: [6, 6],
        bearings: [vec![0.05, 0.25], vec![0.05, 0.25]],
        pedestals: true,
    };
    let scene = hcr_explorer::scene::build(&pair, &frame, &layout, 1.0, None, None);
    let front_z = nodes[nodes.len() / 2] as f32 + pair.spec.face_width as f32 / 2.0;
    for (member, base) in [
        (0, hcr_explorer::scene::colors::PINION),
        (1, hcr_explorer::scene::colors::GEAR),
    ] {
        let face = [base.x * 0.92, base.y * 0.92, base.z * 0.92, 1.0];
        let mut area = 0.0f64;
        let mut count = 0;
        for t in scene.triangles.chunks(3) {
            let on_front = t.iter().all(|v| (v.position[2] - front_z).abs() < 1e-6);
            if t[0].color != face || !on_front {
                continue;
            }
            let [a, b, c] = [t[0].position, t[1].position, t[2].position];
            let cross = f64::from((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
            assert!(
                cross > -1e-12,
                "gear {member}: a front-face triangle faces backwards"
            );
            area += cross / 2.0;
            count += 1;
        }
        let outline =
            hcr_explorer::scene::gear_outline(&pair, member, 0.0, hcr_explorer::scene::GEAR_DETAIL);
        let n = outline.len();
        let shoelace: f64 = (0..n)
            .map(|i| {
                let (p, q) = (outline[i], outline[(i + 1) % n]);
                p[0] * q[1] - q[0] * p[1]
            })
            .sum::<f64>()
            / 2.0;
        assert!(count > 0, "gear {member}: no front face");
        assert!(
            ((area - shoelace) / shoelace).abs() < 1e-4,
            "gear {member}: faces cover {area:e} m², the outline {shoelace:e} m²"
        );
    }
}

#[test]
fn a_multisampled_frame_is_the_same_picture_with_smoother_edges() {
    // GPUs draw the whole frame (3D view and panels in one pass) with 4× MSAA, resolved into
    // the target; lavapipe supports it too, so that path is checked here: the same picture,
    // and more pixels between the gear's colour and the background along the teeth.
    let mut h = paused_hcr_640x480();
    h.set_samples(1);
    let single = h.pixels().unwrap();
    h.set_samples(4);
    assert_eq!(h.samples(), 4, "lavapipe supports 4× MSAA for RGBA8");
    let msaa = h.pixels().unwrap();
    let view = (334, 4, 636, 146);
    let (x0, y0, x1, y1) = view;
    let (mut n, mut far, mut mixed_1, mut mixed_4) = (0, 0, 0, 0);
    // Between the gear's blue and the light background: neither, but on the line between.
    let mixed = |p: &[u8]| {
        let b = i32::from(p[2]) - i32::from(p[0]);
        (15..40).contains(&b) && p[2] > 150
    };
    for y in y0..y1 {
        for x in x0..x1 {
            let i = 4 * (y * 640 + x) as usize;
            n += 1;
            far += usize::from((0..3).any(|c| single[i + c].abs_diff(msaa[i + c]) > 60));
            mixed_1 += usize::from(mixed(&single[i..i + 3]));
            mixed_4 += usize::from(mixed(&msaa[i..i + 3]));
        }
    }
    assert!(
        (far as f64) < 0.02 * n as f64,
        "{far} of {n} pixels differ by more than an edge would"
    );
    assert!(
        mixed_4 > mixed_1 + mixed_1 / 2 + 20,
        "edge pixels: {mixed_1} without MSAA, {mixed_4} with"
    );
}

#[test]
fn the_3d_view_draws_the_running_pair_until_the_edit_is_released() {
    // While a slider is dragged (or an edit fails a check) the editor's design changes but the
    // run does not: the frames, their contacts and angles, belong to the running pair, and the
    // 3D view must draw that pair's gears. After the release the new run's pair is drawn.
    let mut h = paused_hcr_640x480();
    let _ = h.app.apply(Intent::SetRunning(true));
    // The contact ratio of the pair the 3D view draws.
    let eps = |p: &Option<std::sync::Arc<hcr_explorer::sim::geometry::GearPair>>| {
        p.as_ref().map(|p| p.contact_ratio)
    };
    let running = eps(&h.app.live.frame_pair).expect("a frame is drawn with its pair");
    assert!((running - 2.3747).abs() < 5e-4, "{running}");
    // A slider being dragged: the design changes, the run does not.
    h.app.editor.params.pressure_angle_deg = 20.0;
    let _ = h.app.apply(Intent::DesignEdited { restart: false });
    let edited = h.app.editor.last_valid.as_ref().unwrap().contact_ratio;
    assert!(
        (edited - running).abs() > 0.05,
        "the edit changes ε: {edited}"
    );
    for _ in 0..10 {
        h.frame();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        eps(&h.app.live.frame_pair),
        Some(running),
        "still the running pair"
    );
    // The release.
    let _ = h.app.apply(Intent::DesignEdited { restart: true });
    let start = std::time::Instant::now();
    while eps(&h.app.live.frame_pair) != Some(edited) && start.elapsed() < Duration::from_secs(60) {
        h.frame();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        eps(&h.app.live.frame_pair),
        Some(edited),
        "the released edit runs and is drawn"
    );
    let frame = h.app.live.frame.as_ref().unwrap();
    assert_eq!(Some(frame.run_id), h.app.live.run.as_ref().map(|r| r.0));
}

#[test]
fn a_png_export_from_a_bgra_window_is_the_picture_in_rgba_with_its_text() {
    // Windows present in BGRA on most systems; the export renders with the window's renderer
    // (which holds egui's font texture) into a texture of that format and must swap the
    // channels back. Compared with the RGBA picture of the same paused scene.
    let mut h = paused_hcr_640x480();
    let rgba = h.pixels().unwrap();
    let ctx = hcr_explorer::app::gfx::context();
    let mut bgra =
        hcr_explorer::app::gfx::FrameRenderer::new(&h.gpu, wgpu::TextureFormat::Bgra8Unorm, true);
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(640.0, 480.0),
        )),
        ..Default::default()
    };
    let mut px = Vec::new();
    // Two passes: egui sizes its windows in the first.
    for _ in 0..2 {
        px = bgra
            .snapshot(&h.gpu, &ctx, input(), &mut h.app, [640, 480], 1.0)
            .unwrap()
            .1;
    }
    let (x0, y0, x1, y1) = (334, 4, 636, 146);
    let mut differ = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = 4 * (y * 640 + x) as usize;
            differ += usize::from((0..3).any(|c| rgba[i + c].abs_diff(px[i + c]) > 8));
        }
    }
    assert!(
        differ < 50,
        "{differ} pixels of the 3D view differ between the BGRA export and the RGBA picture"
    );
    let orange = |p: &[u8]| p[0] > p[1] && p[1] > p[2] && i32::from(p[0]) - i32::from(p[2]) > 60;
    let blue = |p: &[u8]| i32::from(p[2]) - i32::from(p[0]) > 40 && p[2] > p[1];
    let count = |f: &dyn Fn(&[u8]) -> bool| px.chunks_exact(4).filter(|p| f(p)).count();
    assert!(
        count(&orange) > 500 && count(&blue) > 1000,
        "the gears' hues, not swapped"
    );
    // The panel's text: dark pixels in the parameter panel.
    let mut dark = 0;
    for y in 0..480 {
        for x in 0..320 {
            let i = 4 * (y * 640 + x) as usize;
            dark += usize::from(px[i] < 120 && px[i + 1] < 120 && px[i + 2] < 120);
        }
    }
    assert!(dark > 2000, "the panel has its text ({dark} dark pixels)");
}

#[test]
fn a_fifth_measurement_point_in_the_study_file_is_in_the_explorers_picker() {
    // Channels are data: the run streams a point added in the study file and the live panel's
    // point picker offers it, without any other change.
    use egui_kittest::kittest::Queryable;
    let points = "\n[gearbox]\nmeasurement_points = [\n  { name = \"M1\", shaft = \"input\", position_mm = 50.0 },\n  { name = \"M5\", shaft = \"input\", position_mm = 150.0, on = \"shaft\" },\n]\n";
    let text = format!("{}{points}", hcr_explorer::study::DEFAULT_STUDY_TOML);
    let study = Study::from_toml_str(&text, std::path::Path::new("five.toml")).unwrap();
    let mut a = App::new(study, Some("HCR"), 3000.0, None).unwrap();
    let start = std::time::Instant::now();
    while a.live.traces.t.is_empty() && start.elapsed() < Duration::from_secs(60) {
        a.pump();
        std::thread::sleep(Duration::from_millis(20));
    }
    let info = &a.live.run.as_ref().expect("the run started").1;
    let labels: Vec<String> = info.channels.iter().map(|c| c.label()).collect();
    assert_eq!(labels, ["M1 x", "M1 y", "M5 x", "M5 y"]);
    assert_eq!(a.live.traces.channels.len(), 4);
    assert!(!a.live.traces.channels[3].is_empty(), "M5 y is streamed");
    struct S {
        live: hcr_explorer::app::LiveRun,
        view: hcr_explorer::app::ViewState,
    }
    let mut h = egui_kittest::Harness::builder()
        .with_size(egui::vec2(500.0, 600.0))
        .build_ui_state(
            |ui, s: &mut S| hcr_explorer::app::panels::live_ui(&s.live, &mut s.view, ui, 120.0),
            S {
                live: a.live.clone(),
                view: a.view.clone(),
            },
        );
    h.run();
    h.get_by_label("M5").click();
    h.run();
    assert_eq!(h.state().view.channel, 2, "M5 x chosen");
}

#[test]
fn the_sweep_view_finds_the_speeds_where_two_steady_states_coexist() {
    // Up and down branches of one design: they agree at 1,000 rpm (within 1 %), differ at
    // 2,000 rpm (two stable states: hysteresis), and at 3,000 rpm the down branch has no stable
    // orbit (nothing to compare).
    let v = hcr_explorer::app::SweepView {
        points: vec![vec![
            (1000.0, Some(100.0)),
            (2000.0, Some(100.0)),
            (3000.0, Some(50.0)),
        ]],
        down: vec![vec![
            (1000.0, Some(100.5)),
            (2000.0, Some(900.0)),
            (3000.0, None),
        ]],
        ..Default::default()
    };
    assert_eq!(v.coexisting(), vec![vec![2000.0]]);
}

/// The tip relief sliders as a user drives them: a relief on the HCR pair's tips changes its
/// loaded contact at once (the STE the panel shows, against the loaded contact computed
/// directly), leaves the running design as it is (no restart: the dynamics do not use the
/// relief yet), and "Optimise" finds a relief whose STE P-P is below a fifth of the unmodified
/// one; "No relief" gives the unmodified contact back.
#[test]
fn kittest_relief_sliders_and_optimise_drive_the_loaded_contact() {
    use egui_kittest::kittest::Queryable;
    use hcr_explorer::sim::relief::{Relief, ReliefShape, TipRelief};
    use hcr_explorer::sim::ste::LoadedContact;
    let mut h = editor_harness("HCR", 1200.0, false);
    h.run();
    let plain = h.state().app.editor.loaded.clone().unwrap();
    assert!(plain.relief.is_none());
    h.state_mut().intents.clear();
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "pinion tip C_a1")
        .set_value_accesskit(12.0);
    h.run();
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "pinion length L_a1")
        .set_value_accesskit(6.0);
    h.run();
    let s = h.state();
    assert!(
        s.intents
            .iter()
            .all(|i| matches!(i, Intent::ReliefEdited { .. })),
        "{:?}",
        s.intents
    );
    // Set by value (not dragged): a release, so the Harris map follows too, from its thread.
    assert!(s.intents.contains(&Intent::ReliefEdited { map: true }));
    harris_arrives(&mut h);
    let s = h.state();
    // Two releases, two maps asked for: the one shown is the newer relief's (its family holds
    // the relief of the loaded contact itself; the first release's had no length).
    let own = &s.app.editor.loaded.as_ref().unwrap().relief;
    let map = s.app.editor.harris.as_ref().unwrap();
    assert!(map.curves.iter().any(|c| c.relief == *own), "{own:?}");
    let loaded = s.app.editor.loaded.as_ref().unwrap();
    let pair = s.app.editor.geometry.as_ref().unwrap();
    let expected = LoadedContact::compute(
        pair,
        s.app.editor.tvms.as_ref().unwrap(),
        &Relief {
            pinion: TipRelief {
                amount: 12e-6,
                length: 6e-3,
            },
            gear: TipRelief::default(),
            shape: ReliefShape::Linear,
        },
        200.0,
    )
    .unwrap();
    assert!((loaded.ste.peak_to_peak - expected.ste.peak_to_peak).abs() < 1e-15);
    assert!(loaded.ste.mean > plain.ste.mean);
    let _ = h.get_by_label_contains(&format!(
        "{:.3} / {:.3} µm",
        expected.ste.mean * 1e6,
        expected.ste.peak_to_peak * 1e6
    ));
    // The study's nonlinear mesh (the default) carries the relief into the live run.
    let _ = h.get_by_label_contains("In the dynamics: the live run loads each pair");
    h.get_by_label("Optimise").click();
    h.run();
    let best = h.state().app.editor.loaded.clone().unwrap();
    assert!(
        best.ste.peak_to_peak < 0.2 * plain.ste.peak_to_peak,
        "{} vs {}",
        best.ste.peak_to_peak,
        plain.ste.peak_to_peak
    );
    harris_arrives(&mut h);
    h.get_by_label("No relief").click();
    h.run();
    let back = h.state().app.editor.loaded.clone().unwrap();
    assert_eq!(back.ste.peak_to_peak, plain.ste.peak_to_peak);
}

#[test]
fn a_custom_design_is_kept_while_a_study_design_is_shown() {
    // The tester's case: α set to 16° on a custom design, then HCR, then Custom again: the
    // custom design comes back as it was (it came back as HCR's 18° before).
    let mut a = app("HCR");
    a.editor.params.pressure_angle_deg = 16.0;
    a.apply(Intent::DesignEdited { restart: true });
    assert_eq!(a.editor.choice, DesignChoice::Custom);
    let hcr = a
        .study
        .designs
        .iter()
        .position(|d| d.name == "HCR")
        .unwrap();
    a.apply(Intent::SelectDesign(hcr));
    assert_eq!(a.editor.params.pressure_angle_deg, 18.0);
    a.apply(Intent::SelectCustom);
    assert_eq!(a.editor.choice, DesignChoice::Custom);
    assert_eq!(a.editor.params.pressure_angle_deg, 16.0);
    assert!(
        a.editor
            .geometry
            .as_ref()
            .is_ok_and(|g| (g.spec.pressure_angle - 16f64.to_radians()).abs() < 1e-12),
        "the custom geometry is the one validated"
    );
    // An edit that starts from a study design starts a new custom design from it.
    a.apply(Intent::SelectDesign(hcr));
    a.editor.params.addendum_coefficient = 1.2;
    a.apply(Intent::DesignEdited { restart: true });
    assert_eq!(a.editor.params.pressure_angle_deg, 18.0);
    assert_eq!(a.editor.params.addendum_coefficient, 1.2);
}

/// The design map: opened, it fills the static grid about the edited design; a cell loaded into
/// the editor is that cell's design (its ε) and only moves the marker; a change of another
/// field (the teeth) starts the map again about the new design; its dynamics land cell by cell.
#[test]
fn the_design_map_fills_and_a_clicked_cell_is_loaded_into_the_editor() {
    use hcr_explorer::app::design_map::{COARSE_CELLS, FINE_CELLS};
    use hcr_explorer::study::map::CellStatus;
    let mut a = app("HCR");
    // The map's cells sweep the study's speeds (idle priority, the nonlinear mesh by default):
    // a short range, the map and not the sweep is under test.
    a.study.sweep.speed_max_rpm = 3000.0;
    let wait = |a: &mut App, done: &dyn Fn(&App) -> bool| {
        let start = std::time::Instant::now();
        while !done(a) {
            assert!(
                start.elapsed() < Duration::from_secs(600),
                "the map did not fill"
            );
            a.pump();
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    a.apply(Intent::MapOpen(true));
    wait(&mut a, &|a| !a.map.cells.is_empty());
    assert_eq!(a.map.cells.len(), FINE_CELLS * FINE_CELLS);
    let spec = a.map.fine.clone().unwrap();
    // The map is about the design: α and ha* lie inside it.
    assert!(spec.x.from < 18.0 && spec.x.to > 18.0);
    assert!(spec.y.from < 1.3283 && spec.y.to > 1.3283);
    let (i, cell) = a
        .map
        .cells
        .iter()
        .enumerate()
        .find(|(i, c)| c.status == CellStatus::Ok && i % FINE_CELLS == 7)
        .map(|(i, c)| (i, c.clone()))
        .unwrap();
    let intent = Intent::MapLoadCell {
        alpha_deg: cell.x,
        addendum: cell.y,
    };
    a.apply(intent);
    assert_eq!(a.editor.choice, DesignChoice::Custom);
    let eps = a.editor.geometry.as_ref().unwrap().contact_ratio;
    assert!(
        (eps - cell.contact_ratio).abs() < 1e-12,
        "cell {i}: {eps} vs {}",
        cell.contact_ratio
    );
    assert_eq!(
        a.map.fine.as_ref(),
        Some(&spec),
        "a design on the map moves only its marker"
    );
    assert!(!a.map.cells.is_empty());
    // Another number of teeth: a map about the new design.
    a.editor.params.teeth[0] = 34;
    a.apply(Intent::DesignEdited { restart: true });
    assert!(
        a.map.cells.is_empty(),
        "the map of the old teeth is dropped"
    );
    wait(&mut a, &|a| !a.map.cells.is_empty());
    assert_eq!(a.map.cells.len(), FINE_CELLS * FINE_CELLS);
    // The dynamics land one cell at a time, each with its sweep over the speeds.
    wait(&mut a, &|a| a.map.dynamic_done() >= 2);
    let d = a
        .map
        .dynamic
        .iter()
        .flatten()
        .find(|c| c.dynamics.is_some());
    assert!(d.is_some_and(|c| c.dynamics.unwrap().dmf_rms_max > 0.0));
    assert_eq!(a.map.dynamic.len(), COARSE_CELLS * COARSE_CELLS);
    a.apply(Intent::MapOpen(false));
    assert!(!a.map.open);
}

/// Pumps the app's events until `done` holds (at most `seconds`).
fn pump_until(a: &mut App, seconds: u64, what: &str, done: &dyn Fn(&App) -> bool) {
    let start = std::time::Instant::now();
    while !done(a) {
        assert!(start.elapsed() < Duration::from_secs(seconds), "{what}");
        a.pump();
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// "Compare what you made": the edited design joins the set under a name, gets its column in
/// the table and its curve in the sweep, with the numbers the command line computes for the
/// same design and speed (through the runner, against the study layer directly); a speed where
/// the command line has no physical value is a gap with its reason; the set saves as a study
/// file that reads back; the user's designs can be removed, the study's cannot.
#[test]
fn a_design_added_to_the_comparison_has_the_command_line_s_numbers_in_the_table_and_sweep() {
    let mut a = app("HCR");
    a.editor.params.pressure_angle_deg = 16.0;
    a.apply(Intent::DesignEdited { restart: true });
    a.apply(Intent::AddToComparison("HCR at 16".into()));
    assert_eq!(a.compare.designs.len(), 3);
    assert_eq!(a.study.designs[2].name, "HCR at 16");
    // Refused: a name taken (case aside), an empty one.
    let before = a.compare.designs.len();
    a.apply(Intent::AddToComparison("hcr at 16".into()));
    a.apply(Intent::AddToComparison("  ".into()));
    assert_eq!(a.compare.designs.len(), before);
    assert!(a.export.status.contains("name"), "{}", a.export.status);

    // The table at 3,000 rpm: the added design's column is what the study layer computes.
    pump_until(&mut a, 120, "the table filled", &|a| {
        a.compare.designs.iter().all(|d| d.stats.is_some())
    });
    let study = &a.study;
    let direct = |name: &str, speed: f64| {
        let d = hcr_explorer::study::prepare(study, study.design(name).unwrap()).unwrap();
        let red = d.reduced(&study.run_settings, speed).unwrap();
        d.steady_state(Some(&red), speed, &study.run_settings, false)
            .unwrap()
            .0
    };
    for d in &a.compare.designs {
        let want = direct(&d.name, 3000.0).dmf.rms;
        let got = d.stats.as_ref().unwrap().dmf.rms;
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "{}: {got} vs {want}",
            d.name
        );
    }

    // A short sweep through the resonances: every point as the command line's sweep has it.
    a.study.sweep.speed_min_rpm = 7000.0;
    a.study.sweep.speed_max_rpm = 9000.0;
    a.study.sweep.speed_step_rpm = 500.0;
    a.apply(Intent::StartSweep);
    pump_until(&mut a, 300, "the sweep finished", &|a| !a.sweep.running);
    let designs =
        hcr_explorer::study::prepare_all(&a.study, &a.study.designs.iter().collect::<Vec<_>>())
            .unwrap();
    let speeds = [7000.0, 7500.0, 8000.0, 8500.0, 9000.0];
    let cli =
        hcr_explorer::sim::gearbox::sweep(&designs, &speeds, &a.study.run_settings, &|_, _| {});
    let mut gaps = 0;
    for (i, r) in cli.iter().enumerate() {
        assert_eq!(a.sweep.points[i].len(), speeds.len(), "{}", r.name);
        for ((speed, shown), p) in a.sweep.points[i].iter().zip(&r.points) {
            let want = p
                .as_ref()
                .map_err(ToString::to_string)
                .and_then(hcr_explorer::output::figures::shown_dmf_rms);
            match (shown, want) {
                (Some(v), Ok(w)) => assert!((v - w).abs() <= 1e-9 * w, "{} {speed}", r.name),
                (None, Err(why)) => {
                    gaps += 1;
                    assert_eq!(a.sweep.gap_reason(i, *speed), why, "{} {speed}", r.name);
                }
                (v, w) => panic!("{} {speed}: window {v:?}, command line {w:?}", r.name),
            }
        }
    }
    assert!(
        gaps > 0,
        "the range has speeds without a physical steady state"
    );
    // The sweep's figure has a curve per design, gaps where the window has them.
    let figures = a.figures();
    let sweep = &figures.iter().find(|f| f.0 == "sweep").unwrap().1;
    assert_eq!(sweep.plot.series.len(), 3);

    // Saved, the set reads back as a study with the added design.
    let dir = std::env::temp_dir().join(format!("hcr-gui-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    a.export.dir = dir.clone();
    a.apply(Intent::SaveStudy);
    let saved: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(saved.len(), 1, "{saved:?}");
    let again = Study::from_file(&saved[0]).unwrap();
    assert_eq!(again.designs.len(), 3);
    assert_eq!(
        again.design("HCR at 16").unwrap().pair,
        a.study.designs[2].pair
    );
    // Opened in a fresh window, the saved set is the compared set; a file that does not load
    // leaves it as it was and says why.
    let mut b = app("HCR");
    b.apply(Intent::OpenStudy(dir.join("missing.toml")));
    assert_eq!(b.compare.designs.len(), 2);
    assert!(
        b.export.status.contains("missing.toml"),
        "{}",
        b.export.status
    );
    b.apply(Intent::OpenStudy(saved[0].clone()));
    let names: Vec<&str> = b.compare.designs.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["Standard", "HCR", "HCR at 16"]);
    assert_eq!(b.study.designs[2].pair, a.study.designs[2].pair);
    std::fs::remove_file(&saved[0]).unwrap();

    // The study's own designs stay; the user's go.
    a.apply(Intent::RemoveDesign(0));
    assert_eq!(a.compare.designs.len(), 3);
    a.apply(Intent::RemoveDesign(2));
    assert_eq!(a.compare.designs.len(), 2);
    assert_eq!(a.study.designs.len(), 2);
    assert_eq!(a.sweep.points.len(), 2);
}

/// The design in the editor, not yet added to the compared set, is compared too: after the
/// release of an edit it gets a column in the table (the live run's steady state, at the
/// table's speed) and a curve in the sweep from its own background sweep, with the numbers
/// the command line computes for the same design; added to the set, it is no longer shown
/// twice.
#[test]
fn the_edited_design_has_its_own_column_and_sweep_curve_until_it_is_added() {
    let mut a = app("HCR");
    a.study.sweep.speed_min_rpm = 7000.0;
    a.study.sweep.speed_max_rpm = 9000.0;
    a.study.sweep.speed_step_rpm = 500.0;
    assert!(a.edited_uncompared().is_none(), "a study design as written");
    a.editor.params.pressure_angle_deg = 20.0;
    a.apply(Intent::DesignEdited { restart: true });
    assert!(a.edited_uncompared().is_some());
    assert!(
        a.edited_sweep.running,
        "the release starts the edited design's sweep"
    );
    pump_until(&mut a, 120, "the edited column filled", &|a| {
        a.edited_column().is_some_and(|c| c.1.is_some())
    });
    let column = a.edited_column().unwrap().1.unwrap().dmf.rms;
    pump_until(&mut a, 300, "the edited sweep finished", &|a| {
        !a.edited_sweep.running
    });
    let swept = a.edited_sweep.points[0].clone();
    assert_eq!(swept.len(), 5);
    // A release that changes nothing keeps the sweep; while a slider is dragged away the
    // column and the curve are those of the last release, so they are not shown (pending);
    // dragged back and released, the same sweep is shown again, not computed again.
    let id = a.edited_sweep.id;
    a.apply(Intent::DesignEdited { restart: true });
    assert_eq!(a.edited_sweep.id, id);
    assert!(!a.edited_sweep.running);
    a.editor.params.pressure_angle_deg = 21.0;
    a.apply(Intent::DesignEdited { restart: false });
    assert!(a.edited_sweep_shown().is_none());
    assert!(
        a.edited_column().unwrap().1.is_none(),
        "pending while dragged"
    );
    a.editor.params.pressure_angle_deg = 20.0;
    a.apply(Intent::DesignEdited { restart: true });
    assert_eq!(a.edited_sweep_shown().map(|v| v.id), Some(id));
    pump_until(&mut a, 120, "the edited column back", &|a| {
        a.edited_column().is_some_and(|c| c.1.is_some())
    });
    // The exported sweep figure has the edited design's curve, point for point.
    let figures = a.figures();
    let sweep = &figures.iter().find(|f| f.0 == "sweep").unwrap().1;
    let name = a.design_name();
    let series = sweep.plot.series.iter().find(|s| s.name == name).unwrap();
    assert_eq!(series.points, swept);
    // And so has the CSV written beside the window's plots: a row per speed, the value or
    // why there is none.
    let csv = a.plotted_csv();
    let sweep_rows = |prefix: &str| -> Vec<String> {
        csv.split("# speed sweep")
            .nth(1)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with(prefix))
            .map(str::to_string)
            .collect()
    };
    let rows = sweep_rows("edited,up,");
    assert_eq!(rows.len(), swept.len(), "{rows:?}");
    for (row, (speed, v)) in rows.iter().zip(&swept) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[2].parse::<f64>().unwrap(), *speed);
        match v {
            Some(v) => assert!((f[3].parse::<f64>().unwrap() - v).abs() < 1e-3, "{row}"),
            None => assert!(f[3].parse::<f64>().is_err(), "{row}: a reason"),
        }
    }
    // Added under a name: the same design, now a compared one, computed by the study layer
    // and the command line's sweep.
    a.apply(Intent::AddToComparison("HCR at 20".into()));
    assert!(a.edited_uncompared().is_none(), "no longer shown twice");
    assert!(a.edited_column().is_none());
    let study = &a.study;
    let d = hcr_explorer::study::prepare(study, study.design("HCR at 20").unwrap()).unwrap();
    let red = d.reduced(&study.run_settings, 3000.0).unwrap();
    let want = d
        .steady_state(Some(&red), 3000.0, &study.run_settings, false)
        .unwrap()
        .0
        .dmf
        .rms;
    assert!((column - want).abs() <= 1e-9 * want, "{column} vs {want}");
    let speeds: Vec<f64> = swept.iter().map(|p| p.0).collect();
    assert_eq!(speeds, [7000.0, 7500.0, 8000.0, 8500.0, 9000.0]);
    let cli = hcr_explorer::sim::gearbox::sweep(&[d], &speeds, &study.run_settings, &|_, _| {});
    // The CSV's run-down rows: each value, or each gap with the command line's reason on that
    // branch (the nonlinear mesh, the default, follows both).
    let down = &cli[0]
        .branches
        .as_ref()
        .expect("the nonlinear mesh follows both branches")
        .down;
    let down_rows = sweep_rows("edited,down,");
    assert_eq!(down_rows.len(), speeds.len(), "{down_rows:?}");
    for (row, p) in down_rows.iter().zip(down) {
        let f: Vec<&str> = row.splitn(4, ',').collect();
        match p
            .state
            .as_ref()
            .map_err(ToString::to_string)
            .and_then(hcr_explorer::output::figures::shown_dmf_rms)
        {
            Ok(w) => assert!((f[3].parse::<f64>().unwrap() - w).abs() < 1e-3, "{row}"),
            Err(why) => assert_eq!(f[3].trim_matches('"'), why, "{row}"),
        }
    }
    for ((speed, shown), p) in swept.iter().zip(&cli[0].points) {
        let want = p
            .as_ref()
            .map_err(ToString::to_string)
            .and_then(hcr_explorer::output::figures::shown_dmf_rms);
        match (shown, want) {
            (Some(v), Ok(w)) => assert!((v - w).abs() <= 1e-9 * w, "{speed}: {v} vs {w}"),
            (None, Err(_)) => {}
            (v, w) => panic!("{speed}: window {v:?}, command line {w:?}"),
        }
    }
}

/// The model's validity warnings in the window are the command line's: the HCR pair at module
/// 7.5 mm is outside the Sainsot fit's range and 50 % from ISO 6336 (the window once said "OK:
/// all geometry checks pass" there).
#[test]
fn the_window_warns_where_the_command_line_warns() {
    let mut a = app("HCR");
    a.editor.params.module_mm = 7.5;
    a.apply(Intent::DesignEdited { restart: false });
    let window = a.editor.warnings();
    let study =
        hcr_explorer::study::DEFAULT_STUDY_TOML.replace("module_mm = 2.75", "module_mm = 7.5");
    assert_ne!(study, hcr_explorer::study::DEFAULT_STUDY_TOML);
    let file = std::env::temp_dir().join(format!("hcr-gui-m75-{}.toml", std::process::id()));
    std::fs::write(&file, study).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hcr-explorer"))
        .args(["tvms", "--format", "json", "--config"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let hcr = v["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "HCR")
        .unwrap();
    let cli: Vec<String> = hcr["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect();
    assert_eq!(window, cli);
    assert!(window.iter().any(|w| w.contains("Sainsot")), "{window:?}");
    assert!(window.iter().any(|w| w.contains("ISO 6336")), "{window:?}");
    // The paper's HCR pair itself is inside both.
    let a = app("HCR");
    assert!(a.editor.warnings().is_empty(), "{:?}", a.editor.warnings());
}

/// The mesh close-up draws the path of contact in the zones the contact ratio gives: the
/// Standard pair (ε = 1.56) one- and two-pair zones and no three-pair zone, the HCR pair
/// (ε = 2.37) two- and three-pair zones and no one-pair zone; both gears' outlines are there.
#[test]
fn the_mesh_close_up_shows_the_zones_of_the_contact_ratio() {
    use hcr_explorer::app::closeup::zone_color;
    let near = |c: egui::Color32| {
        move |p: [u8; 4]| {
            (i32::from(p[0]) - i32::from(c.r())).abs() < 8
                && (i32::from(p[1]) - i32::from(c.g())).abs() < 8
                && (i32::from(p[2]) - i32::from(c.b())).abs() < 8
        }
    };
    for (design, one, three) in [("Standard", true, false), ("HCR", false, true)] {
        let mut h = settled(design, 1280, 800, 300);
        let _ = h.app.apply(Intent::SetRunning(false));
        h.frame();
        let px = h.pixels().unwrap();
        // The close-up: the right 58 % of the centre, above the plots.
        let closeup = (740, 80, 1275, 430);
        let has = |c| share(&px, 1280, closeup, near(c)) > 0.0005;
        assert_eq!(has(zone_color(1)), one, "{design}: one-pair zone");
        assert!(has(zone_color(2)), "{design}: two-pair zone");
        assert_eq!(has(zone_color(3)), three, "{design}: three-pair zone");
        let orange =
            |p: [u8; 4]| p[0] > p[1] && p[1] > p[2] && i32::from(p[0]) - i32::from(p[2]) > 60;
        let blue = |p: [u8; 4]| i32::from(p[2]) - i32::from(p[0]) > 40 && p[2] > p[1];
        assert!(
            share(&px, 1280, closeup, orange) > 0.005,
            "{design}: pinion outline"
        );
        assert!(
            share(&px, 1280, closeup, blue) > 0.005,
            "{design}: gear outline"
        );
    }
}

/// The pressure angle and addendum sliders know where the design stops being valid: the valid
/// interval holds the design's value, its ends pass the geometry checks, one scan step beyond
/// the upper end fails with the reason the slider gives, and an edit of another field (the
/// pinion's teeth) moves the limits.
#[test]
fn the_sliders_mark_where_the_geometry_checks_fail() {
    use hcr_explorer::study::fields::{ADDENDUM, PRESSURE_ANGLE};
    let mut a = app("HCR");
    let check = |p: &hcr_explorer::study::PairConfig| {
        p.to_gear_pair(std::path::Path::new("explorer"))
            .map_err(|e| hcr_explorer::app::in_words(&e.to_string()))
    };
    let limit = a.editor.limits[1].clone();
    let (lo, hi) = limit.valid.expect("a valid range of ha*");
    assert!(lo <= 1.3283 && 1.3283 <= hi, "{lo}..{hi}");
    assert!(
        hi < ADDENDUM.max,
        "the HCR pair's tips become pointed before ha* = 2"
    );
    let with = |v: f64| {
        let mut p = a.editor.params.clone();
        p.addendum_coefficient = v;
        p
    };
    assert!(check(&with(hi)).is_ok());
    let step = (ADDENDUM.max - ADDENDUM.min) / (hcr_explorer::app::LIMIT_SAMPLES - 1) as f64;
    let beyond = check(&with(hi + step)).unwrap_err();
    assert_eq!(limit.reasons[1].as_deref(), Some(beyond.as_str()));
    assert!(limit
        .invalid
        .iter()
        .any(|&(x, y)| x <= hi + step && hi + step <= y));
    // The pressure angle's range holds 18°.
    let (alo, ahi) = a.editor.limits[0].valid.unwrap();
    assert!(alo <= 18.0 && 18.0 <= ahi && (alo > PRESSURE_ANGLE.min || ahi < PRESSURE_ANGLE.max));
    // Fewer pinion teeth undercut sooner: the pressure angle's valid range starts higher.
    a.editor.params.teeth[0] = 18;
    a.apply(Intent::DesignEdited { restart: false });
    let (alo18, _) = a.editor.limits[0].valid.unwrap();
    assert!(alo18 > alo, "{alo18} vs {alo}");

    // The sliders under "More geometry" are marked too, each against the check that limits
    // it: the pinion's teeth (a logarithmic track) from below, its profile shift from above.
    let a = app("HCR");
    for (k, f) in hcr_explorer::app::LIMITED_FIELDS.iter().enumerate() {
        let limit = &a.editor.limits[k];
        let (lo, hi) = limit.valid.expect("the design's own value is valid");
        let own = (f.get)(&a.editor.params);
        assert!(
            lo <= own && own <= hi,
            "{}: {own} in {lo}..{hi}",
            f.field.key
        );
        // Each end of the valid range passes; just beyond it (where the range is not the
        // slider's whole track) fails with the reason shown.
        for (bound, reason, dir) in [(lo, &limit.reasons[0], -1.0), (hi, &limit.reasons[1], 1.0)] {
            let mut p = a.editor.params.clone();
            (f.set)(&mut p, bound);
            assert!(check(&p).is_ok(), "{} at {bound}", f.field.key);
            if let Some(why) = reason {
                let t = hcr_explorer::app::slider_position(f.field, bound)
                    + dir / (hcr_explorer::app::LIMIT_SAMPLES - 1) as f64;
                let mut q = a.editor.params.clone();
                let beyond = f.field.min + (f.field.max - f.field.min) * t.clamp(0.0, 1.0);
                let beyond = if hcr_explorer::app::logarithmic_slider(f.field) {
                    (f.field.min.ln() + t * (f.field.max.ln() - f.field.min.ln())).exp()
                } else {
                    beyond
                };
                (f.set)(&mut q, beyond);
                let failed = check(&q).err();
                if f.field.key == "teeth" {
                    // Whole teeth: the next sample may round to a neighbour of the one scanned.
                    assert!(failed.is_some(), "teeth {beyond}");
                } else {
                    assert_eq!(failed.as_ref(), Some(why), "{} at {beyond}", f.field.key);
                }
            }
        }
    }
    let teeth = &a.editor.limits[3];
    let (z_lo, _) = teeth.valid.unwrap();
    assert!(z_lo > 5.0 && z_lo < 36.0, "few pinion teeth fail: {z_lo}");
    assert!(teeth.reasons[0].is_some(), "and say why");
    let shift = &a.editor.limits[5];
    let (_, x_hi) = shift.valid.unwrap();
    assert!(
        x_hi < 1.5,
        "a large profile shift points the pinion's tip: {x_hi}"
    );
}

/// The window at 1024 × 640, 1280 × 800 and 1920 × 1080 (the whole layout, driven through
/// kittest), with the study's two designs and with an edited third: the controls of the plots
/// and the table lie inside the window, each column's controls end before the next column
/// starts, every plot has three tick labels or more on each axis, and at the large size the
/// plots are taller than at the small one.
#[test]
fn every_plot_control_and_the_table_fit_the_window_at_three_sizes() {
    use egui_kittest::kittest::Queryable;
    use hcr_explorer::app::gfx::layout;
    let mut heights = Vec::new();
    let sizes = [(1024.0f32, 640.0f32), (1280.0, 800.0), (1920.0, 1080.0)];
    // The study's design, and an edited one (a third curve, column and strip in each plot).
    for (k, (w, h)) in sizes.into_iter().chain(sizes).enumerate() {
        let edited = k >= sizes.len();
        let mut a = app("HCR");
        if edited {
            // A short sweep: the layout, not the sweep, is under test.
            a.study.sweep.speed_max_rpm = 2000.0;
            a.editor.params.pressure_angle_deg = 20.0;
            a.apply(Intent::DesignEdited { restart: true });
        }
        // The table filled and a millisecond of live trace (on a busy machine the first frames
        // carry only a few steps, and a trace 0.05 ms long has two time marks).
        pump_until(&mut a, 120, "the table filled", &|a| {
            let t = &a.live.traces.t;
            a.compare.designs.iter().all(|d| d.stats.is_some())
                && a.live.frame.is_some()
                && a.edited_column().is_none_or(|c| c.1.is_some())
                && a.editor.harris_pending.is_none()
                && t.back().zip(t.front()).is_some_and(|(b, f)| b - f >= 1e-3)
        });
        let mut harness = egui_kittest::Harness::builder()
            .with_size(egui::vec2(w, h))
            .build_ui_state(
                move |ui, a: &mut App| {
                    let _ = layout(a, ui, [w, h]);
                },
                a,
            );
        harness.run();
        let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w, h));
        let rect = |label: &str| harness.get_by_label(label).rect();
        // The plots' panel holds its content: what does not fit would push its top up over
        // the 3D view and under the panel's own top line.
        let plots_top = h - (h * 0.4).clamp(330.0, 560.0);
        for label in [
            "Mesh stiffness:",
            "Steady state at 3,000 rpm",
            "Speed sweep",
        ] {
            let r = rect(label);
            assert!(
                r.top() >= plots_top,
                "{w}×{h} (edited: {edited}): \"{label}\" at {r:?} is above the plots' panel \
                 (from {plots_top})"
            );
        }
        // With a third column the reductions go under the values (the table keeps to its
        // column); every column head is inside the window, none reached only by scrolling.
        let reduction = if edited {
            "under each: vs Standard"
        } else {
            "vs Standard"
        };
        let mut labels = vec![
            "Run sweep",
            reduction,
            "Steady state at 3,000 rpm",
            "M4",
            "load share",
            "STE",
        ];
        if edited {
            labels.push("edited");
        }
        for label in labels {
            for r in harness.get_all_by_label(label).map(|n| n.rect()) {
                assert!(
                    screen.expand(0.5).contains_rect(r),
                    "{w}×{h} (edited: {edited}): \"{label}\" at {r:?} is outside the window"
                );
            }
        }
        // Every plot of the panel: inside the window, and three tick labels or more on each
        // axis; in the loaded contact's other view too.
        let what = format!("{w}×{h} (edited: {edited})");
        plots_have_tick_labels(&harness, &what, plots_top);
        // The columns: the first's controls end before the second's start, and the second's
        // (the channel picker's last button) before the table.
        let live = harness.get_by_label_contains("Live:").rect();
        assert!(
            rect("load share").right() <= live.left(),
            "{w}×{h}: loaded-contact row"
        );
        let table = rect("Steady state at 3,000 rpm");
        let directions = harness
            .get_all_by_label("y")
            .map(|n| n.rect())
            .collect::<Vec<_>>();
        assert!(
            directions
                .iter()
                .any(|r| r.right() <= table.left() && r.left() > live.left()),
            "{w}×{h}: the channel picker runs into the table ({directions:?} vs {table:?})"
        );
        if !edited {
            heights.push(h - rect("Run sweep").top());
        }
        harness.state_mut().view.ste_view = hcr_explorer::app::SteView::Share;
        harness.run();
        plots_have_tick_labels(&harness, &format!("{what}, load share"), plots_top);
    }
    // The sweep plot (under "Run sweep") grows with the window.
    assert!(heights[2] > heights[0] + 40.0, "{heights:?}");
}

/// Each plot of the explorer's bottom panel lies inside the window under `plots_top`, with
/// three or more tick labels on each axis: the numbers egui_plot painted, inside their clip,
/// right-aligned 4 points left of the plot's frame (found in egui_plot's memory) or under it.
fn plots_have_tick_labels(harness: &egui_kittest::Harness<'_, App>, what: &str, plots_top: f32) {
    use hcr_explorer::app::panels::plot_id;
    let screen = harness.ctx.content_rect();
    let texts = painted_texts(&harness.output().shapes);
    let number = |t: &str| {
        !t.is_empty()
            && t.chars().any(|c| c.is_ascii_digit())
            && t.chars().all(|c| c.is_ascii_digit() || ",.-−".contains(c))
    };
    // (The Harris map in the left panel too, where that panel is not scrolled past its x
    // axis: at 1024 × 640 its labels are below the window until the panel is scrolled.)
    for name in ["tvms", "ste", "dmf", "accel", "sweep", "harris"] {
        let frame = *egui_plot::PlotMemory::load(&harness.ctx, plot_id(name))
            .unwrap_or_else(|| panic!("{what}: no plot \"{name}\""))
            .transform()
            .frame();
        if name == "harris" && frame.bottom() + 20.0 > screen.bottom() {
            continue;
        }
        assert!(
            screen.contains_rect(frame) && (name == "harris" || frame.top() >= plots_top),
            "{what}: plot {name} at {frame:?}"
        );
        let ys: Vec<&str> = texts
            .iter()
            .filter(|(t, r)| {
                number(t)
                    // egui_plot ends a y label 4 points left of the frame.
                    && (r.right() - (frame.left() - 4.0)).abs() < 3.0
                    && frame.y_range().contains(r.center().y)
            })
            .map(|(t, _)| t.as_str())
            .collect();
        let xs: Vec<&str> = texts
            .iter()
            .filter(|(t, r)| {
                number(t)
                    && r.top() >= frame.bottom() - 2.0
                    && r.top() <= frame.bottom() + 16.0
                    && frame
                        .expand2(egui::vec2(12.0, 0.0))
                        .x_range()
                        .contains(r.center().x)
            })
            .map(|(t, _)| t.as_str())
            .collect();
        assert!(
            ys.len() >= 3 && xs.len() >= 3,
            "{what}: plot {name} ({:.0} points tall) has the tick labels y {ys:?}, x {xs:?}",
            frame.height()
        );
    }
}

/// The unrotated texts painted in a frame and seen (their middle inside their clip), with
/// where they lie.
fn painted_texts(shapes: &[egui::epaint::ClippedShape]) -> Vec<(String, egui::Rect)> {
    fn walk(shape: &egui::Shape, clip: egui::Rect, out: &mut Vec<(String, egui::Rect)>) {
        match shape {
            egui::Shape::Text(t) if t.angle == 0.0 => {
                let r = t.visual_bounding_rect();
                if clip.contains(r.center()) {
                    out.push((t.galley.text().to_string(), r));
                }
            }
            egui::Shape::Vec(v) => v.iter().for_each(|s| walk(s, clip, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    for c in shapes {
        walk(&c.shape, c.clip_rect, &mut out);
    }
    out
}

#[test]
fn geometry_messages_in_the_window_name_the_quantity_and_round_the_bounds() {
    let message = "explorer: pair \"custom from HCR\": addendum_coefficient = 1.6 is outside the \
                   allowed range [0.3, 1.51403]";
    assert_eq!(
        hcr_explorer::app::in_words(message),
        "addendum coefficient = 1.6 is outside the range this design allows, 0.3 to 1.514"
    );
    // The editor shows it so for a real design: at 30° the rack's tooth is pointed above
    // ha* = π / (4 tan α) − c* = 1.11, below the HCR pair's 1.3283.
    let mut a = app("HCR");
    a.editor.params.pressure_angle_deg = 30.0;
    a.apply(Intent::DesignEdited { restart: false });
    let e = a.editor.geometry.clone().unwrap_err();
    assert!(
        e.starts_with("addendum coefficient = 1.3283 is outside the range this design allows"),
        "{e}"
    );
}
