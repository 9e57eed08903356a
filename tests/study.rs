//! The study layer: every field of the study file against the one table of ranges
//! (`study::fields`), set just outside its range (a one-line error that names the file, the
//! field, the value and the range) and at its bounds (accepted: a valid study, and for the
//! gearbox's, simulation's and sweep's fields a model that builds).

use hcr_explorer::study::Study;
use hcr_explorer::study::{
    fields::{self, Field},
    prepare, StudyConfig, DEFAULT_STUDY_TOML,
};
use hcr_explorer::units::six_figures;
use toml::Value;

/// One place of the study file: a path of keys and array indices from the top.
#[derive(Debug, Clone, Copy)]
enum Key {
    K(&'static str),
    I(usize),
}
use Key::{I, K};

/// A field at a place, with its effective range there (a bound that depends on another value
/// is given as it is for the embedded study) and whether it is a whole number.
struct Case {
    path: &'static [Key],
    field: Field,
    range: Option<(f64, f64)>,
    integer: bool,
    /// The model is built at the bounds too (gearbox, simulation and sweep fields; a pair's
    /// geometry at one extreme of one field may fail a geometry check instead).
    model: bool,
    /// The values tried inside, where they are not the bounds.
    inside: Option<[f64; 2]>,
}

const fn case(path: &'static [Key], field: Field) -> Case {
    Case {
        path,
        field,
        range: None,
        integer: false,
        model: false,
        inside: None,
    }
}

fn cases() -> Vec<Case> {
    use fields as f;
    let pair = |key: &'static [Key], field: Field| case(key, field);
    let mut v = vec![
        pair(&[K("pair"), I(1), K("module_mm")], f::MODULE),
        pair(
            &[K("pair"), I(1), K("pressure_angle_deg")],
            f::PRESSURE_ANGLE,
        ),
        pair(&[K("pair"), I(1), K("addendum_coefficient")], f::ADDENDUM),
        pair(
            &[K("pair"), I(1), K("tip_clearance_coefficient")],
            f::CLEARANCE,
        ),
        pair(
            &[K("pair"), I(1), K("profile_shift"), I(0)],
            f::PROFILE_SHIFT,
        ),
        pair(
            &[K("pair"), I(1), K("profile_shift"), I(1)],
            f::PROFILE_SHIFT,
        ),
        pair(&[K("pair"), I(1), K("face_width_mm")], f::FACE_WIDTH),
        Case {
            // Its largest value is the full round that fits the rack's tip, computed.
            range: Some((
                0.0,
                hcr_explorer::sim::geometry::full_round_coefficient(
                    18f64.to_radians(),
                    1.3283,
                    0.25,
                ),
            )),
            ..pair(
                &[K("pair"), I(1), K("rack_tip_radius_coefficient")],
                f::RACK_TIP_RADIUS,
            )
        },
        pair(&[K("pair"), I(1), K("bore_diameter_mm"), I(0)], f::BORE),
        pair(
            &[K("pair"), I(1), K("youngs_modulus_gpa")],
            f::PAIR_YOUNGS_MODULUS,
        ),
        pair(&[K("pair"), I(1), K("poisson_ratio")], f::POISSON),
        pair(
            &[K("pair"), I(1), K("center_distance_mm")],
            f::CENTER_DISTANCE,
        ),
        pair(&[K("pair"), I(1), K("backlash_um")], f::BACKLASH),
        pair(&[K("pair"), I(1), K("helix_angle_deg")], f::HELIX_ANGLE),
        pair(
            &[K("pair"), I(1), K("paper"), K("contact_ratio")],
            f::PAPER_CONTACT_RATIO,
        ),
        pair(
            &[K("pair"), I(1), K("paper"), K("total_mean_n_per_mm")],
            f::PAPER_STIFFNESS.keyed("total_mean_n_per_mm"),
        ),
        pair(
            &[K("pair"), I(1), K("paper"), K("variation")],
            f::PAPER_VARIATION,
        ),
    ];
    for (path, field) in [
        (&[K("pair"), I(1), K("teeth"), I(0)][..], f::TEETH),
        (&[K("pair"), I(1), K("teeth"), I(1)][..], f::TEETH),
        (
            &[K("mesh_stiffness"), K("samples_per_cycle")][..],
            f::SAMPLES_PER_CYCLE,
        ),
    ] {
        v.push(Case {
            integer: true,
            ..case(path, field)
        });
    }
    let model = |path: &'static [Key], field: Field| Case {
        model: true,
        ..case(path, field)
    };
    v.extend([
        model(&[K("gearbox"), K("youngs_modulus_gpa")], f::YOUNGS_MODULUS),
        model(&[K("gearbox"), K("poisson_ratio")], f::POISSON),
        model(&[K("gearbox"), K("density_kg_m3")], f::DENSITY),
        model(&[K("gearbox"), K("pedestal_mass_kg")], f::PEDESTAL_MASS),
        model(
            &[K("gearbox"), K("pedestal_stiffness_n_per_m")],
            f::PEDESTAL_STIFFNESS,
        ),
        model(
            &[K("gearbox"), K("pedestal_damping_ns_per_m")],
            f::PEDESTAL_DAMPING,
        ),
        model(&[K("gearbox"), K("input_torque_nm")], f::TORQUE),
        model(&[K("gearbox"), K("mesh_damping_ratio")], f::MESH_DAMPING),
        model(
            &[K("gearbox"), K("rayleigh_damping_ratio")],
            f::RAYLEIGH_RATIO,
        ),
        Case {
            // The second frequency (5,000 Hz) must stay above it.
            inside: Some([1e-3, 4999.0]),
            ..model(
                &[K("gearbox"), K("rayleigh_frequencies_hz"), I(0)],
                f::RAYLEIGH_FREQUENCY,
            )
        },
        Case {
            range: Some((500.0 * 1.0001, 1e6)),
            ..model(
                &[K("gearbox"), K("rayleigh_frequencies_hz"), I(1)],
                f::RAYLEIGH_FREQUENCY,
            )
        },
        model(
            &[K("gearbox"), K("input_shaft"), K("inertia_kg_m2")],
            f::INERTIA,
        ),
        Case {
            range: Some((0.0, 39.6)),
            ..model(
                &[
                    K("gearbox"),
                    K("input_shaft"),
                    K("segments"),
                    I(0),
                    K("inner_diameter_mm"),
                ],
                f::INNER_DIAMETER,
            )
        },
        model(
            &[
                K("gearbox"),
                K("output_shaft"),
                K("bearings"),
                I(1),
                K("radial_stiffness_n_per_m"),
            ],
            f::RADIAL_STIFFNESS,
        ),
        model(
            &[
                K("gearbox"),
                K("output_shaft"),
                K("bearings"),
                I(0),
                K("radial_damping_ns_per_m"),
            ],
            f::RADIAL_DAMPING,
        ),
        model(
            &[
                K("gearbox"),
                K("input_shaft"),
                K("bearings"),
                I(0),
                K("axial_stiffness_n_per_m"),
            ],
            f::AXIAL_STIFFNESS,
        ),
        model(
            &[
                K("gearbox"),
                K("input_shaft"),
                K("bearings"),
                I(0),
                K("tilt_stiffness_nm_per_rad"),
            ],
            f::TILT_STIFFNESS,
        ),
        model(&[K("simulation"), K("newmark_gamma")], f::NEWMARK_GAMMA),
        model(&[K("simulation"), K("newmark_beta")], f::NEWMARK_BETA),
        model(
            &[K("simulation"), K("steady_state_tolerance")],
            f::TOLERANCE,
        ),
        model(&[K("simulation"), K("extra_time_s")], f::EXTRA_TIME),
        model(
            &[K("simulation"), K("modal_cutoff_mode_factor")],
            f::CUTOFF_MODE,
        ),
        model(
            &[K("simulation"), K("modal_cutoff_mesh_factor")],
            f::CUTOFF_MESH,
        ),
        Case {
            // The highest speed (15,000 rpm) must stay at or above it.
            inside: Some([10.0, 15000.0]),
            ..model(
                &[K("sweep"), K("speed_min_rpm")],
                f::SPEED.keyed("speed_min_rpm"),
            )
        },
        Case {
            range: Some((1000.0, 100_000.0)),
            ..model(
                &[K("sweep"), K("speed_max_rpm")],
                f::SPEED.keyed("speed_max_rpm"),
            )
        },
        model(&[K("sweep"), K("speed_step_rpm")], f::SPEED_STEP),
    ]);
    for (path, field) in [
        (
            &[K("simulation"), K("steps_per_mesh_period")][..],
            f::STEPS_PER_PERIOD,
        ),
        (
            &[K("simulation"), K("steps_per_mode_period")][..],
            f::STEPS_PER_MODE,
        ),
        (&[K("simulation"), K("min_window_periods")][..], f::WINDOW),
        (&[K("simulation"), K("refinement")][..], f::REFINEMENT),
    ] {
        v.push(Case {
            integer: true,
            ..model(path, field)
        });
    }
    v.push(Case {
        integer: true,
        // The gear and the bearings (at 50, 150, 250 mm of 300 mm) need nodes there: a
        // multiple of 6 elements. The largest, 996, makes a 6,000-DOF model whose dense modes
        // take minutes; 96 stands for many.
        inside: Some([6.0, 96.0]),
        ..model(
            &[
                K("gearbox"),
                K("input_shaft"),
                K("segments"),
                I(0),
                K("elements"),
            ],
            f::ELEMENTS,
        )
    });
    v
}

/// The embedded study with every section written out (the defaults filled in).
fn full_study() -> Value {
    let raw: StudyConfig = toml::from_str(DEFAULT_STUDY_TOML).unwrap();
    Value::try_from(raw).unwrap()
}

fn set(doc: &mut Value, path: &[Key], v: Value) {
    let mut at = doc;
    for (i, k) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        at = match *k {
            K(name) => {
                let t = at.as_table_mut().unwrap();
                if last {
                    t.insert(name.into(), v);
                    return;
                }
                t.entry(name).or_insert(Value::Table(Default::default()))
            }
            I(j) => {
                let a = at.as_array_mut().unwrap();
                if last {
                    a[j] = v;
                    return;
                }
                &mut a[j]
            }
        };
    }
}

fn with_value(c: &Case, x: f64) -> String {
    let mut doc = full_study();
    let v = if c.integer {
        Value::Integer(x as i64)
    } else {
        Value::Float(x)
    };
    set(&mut doc, c.path, v);
    toml::to_string(&doc).unwrap()
}

#[test]
fn every_field_just_outside_its_range_is_refused_in_one_line_that_names_it() {
    let file = std::path::Path::new("prop.toml");
    for c in cases() {
        let (min, max) = c.range.unwrap_or((c.field.min, c.field.max));
        let outside = if c.integer {
            vec![max + 1.0, min - 1.0]
        } else {
            let eps = |b: f64| b.abs().max(1.0) * 1e-6;
            vec![max + eps(max), min - eps(min)]
        };
        for x in outside {
            if c.integer && x < 0.0 {
                continue; // a negative count is a type error of the file, not a range
            }
            let text = with_value(&c, x);
            let e = match Study::from_toml_str(&text, file) {
                Ok(_) => panic!("{:?} = {x} was accepted", c.path),
                Err(e) => e.to_string(),
            };
            assert!(!e.contains('\n'), "{:?}: not one line: {e}", c.path);
            for needle in [
                "prop.toml".to_string(),
                format!("[{}, {}]", six_figures(min), six_figures(max)),
            ] {
                assert!(
                    e.contains(&needle),
                    "{:?} = {x}: {needle:?} missing in {e}",
                    c.path
                );
            }
            // The field by its key, and the value as given (to the figures that tell it from
            // the bound).
            let after = e
                .split_once(c.field.key)
                .and_then(|(_, rest)| rest.split_once(" = "))
                .map(|(_, rest)| rest.split_whitespace().next().unwrap_or(""))
                .unwrap_or_else(|| panic!("{:?}: no `{} = ` in {e}", c.path, c.field.key));
            let shown: f64 = after.parse().unwrap_or(f64::NAN);
            let bound = if x > max { max } else { min };
            assert!(
                (shown - x).abs() <= 5e-6 * x.abs().max(1e-9) && shown != bound,
                "{:?}: the value reads {after} for {x} in {e}",
                c.path
            );
        }
    }
}

#[test]
fn every_field_at_its_bounds_is_accepted() {
    let file = std::path::Path::new("prop.toml");
    for c in cases() {
        let (min, max) = c.range.unwrap_or((c.field.min, c.field.max));
        for x in c.inside.unwrap_or([min, max]) {
            let text = with_value(&c, x);
            match Study::from_toml_str(&text, file) {
                Ok(study) => {
                    if c.model {
                        let d = study.design("HCR").unwrap();
                        if let Err(e) = prepare(&study, d) {
                            panic!("{:?} = {x}: the model does not build: {e}", c.path);
                        }
                    }
                }
                Err(e) => {
                    // A pair's geometry at one extreme may fail a check of the physics (a
                    // pointed tip, interference): never the range of the field itself.
                    let e = e.to_string();
                    assert!(
                        !c.model && !e.contains(&format!("{} = ", c.field.key)),
                        "{:?} = {x} refused: {e}",
                        c.path
                    );
                }
            }
        }
    }
}

#[test]
fn a_toml_error_in_a_crlf_file_names_the_right_pair_in_one_line() {
    // Windows line ends (two bytes each) and non-ASCII text (Ø, –) before the error: the
    // line, the column and the pair are still the right ones.
    let text = hcr_explorer::study::DEFAULT_STUDY_TOML
        .replacen(
            "addendum_coefficient = 1.3283",
            "addendum_coeficient = 1.3283",
            1,
        )
        .replace('\n', "\r\n");
    let e = Study::from_toml_str(&text, std::path::Path::new("crlf.toml"))
        .unwrap_err()
        .to_string();
    let line = hcr_explorer::study::DEFAULT_STUDY_TOML
        .lines()
        .position(|l| l.starts_with("addendum_coefficient = 1.3283"))
        .unwrap()
        + 1;
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains(&format!("line {line}, column 1")), "{e}");
    assert!(e.contains("pair \"HCR\""), "{e}");
    assert!(e.contains("unknown field `addendum_coeficient`"), "{e}");
}

/// Every number of the full study (path from the top, in document order), for the fuzzer.
fn numeric_paths(v: &Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Integer(_) | Value::Float(_) => out.push(at.clone()),
        Value::Table(t) => {
            for (k, x) in t {
                at.push(k.clone());
                numeric_paths(x, at, out);
                at.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(format!("#{i}"));
                numeric_paths(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn set_path(doc: &mut Value, path: &[String], v: Value) {
    let mut at = doc;
    for (i, k) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        let next = match k.strip_prefix('#') {
            Some(j) => {
                let j: usize = j.parse().unwrap();
                &mut at.as_array_mut().unwrap()[j]
            }
            None => at.as_table_mut().unwrap().get_mut(k).unwrap(),
        };
        if last {
            *next = v;
            return;
        }
        at = next;
    }
}

/// What a fuzz case does to the full study: set a number to a hostile value, lengthen an
/// array, or damage the text itself.
#[derive(Debug, Clone)]
enum Damage {
    Value { path: usize, value: Value },
    ExtraElement { path: usize },
    Text { at: usize, edit: u8 },
}

fn hostile_value() -> impl proptest::strategy::Strategy<Value = Value> {
    use proptest::prelude::*;
    prop_oneof![
        Just(Value::Float(f64::NAN)),
        Just(Value::Float(f64::INFINITY)),
        Just(Value::Float(f64::NEG_INFINITY)),
        Just(Value::Float(0.0)),
        Just(Value::Float(-0.0)),
        Just(Value::Float(1e300)),
        Just(Value::Float(-1e300)),
        Just(Value::Float(1e-300)),
        Just(Value::Integer(0)),
        Just(Value::Integer(-1)),
        Just(Value::Integer(i64::MAX)),
        Just(Value::String("12".into())),
        Just(Value::Boolean(true)),
        (-30.0f64..30.0).prop_map(|e| Value::Float(10f64.powf(e))),
        (-30.0f64..30.0).prop_map(|e| Value::Float(-(10f64.powf(e)))),
        (0.0f64..2.0).prop_map(Value::Float),
        (0i64..2000).prop_map(Value::Integer),
    ]
}

fn damage() -> impl proptest::strategy::Strategy<Value = Damage> {
    use proptest::prelude::*;
    prop_oneof![
        6 => (any::<usize>(), hostile_value()).prop_map(|(path, value)| Damage::Value { path, value }),
        1 => any::<usize>().prop_map(|path| Damage::ExtraElement { path }),
        3 => (any::<usize>(), any::<u8>()).prop_map(|(at, edit)| Damage::Text { at, edit }),
    ]
}

/// Applies `d` to the full study's text.
fn damaged(d: &Damage) -> String {
    let mut doc = full_study();
    let mut paths = Vec::new();
    numeric_paths(&doc, &mut Vec::new(), &mut paths);
    match d {
        Damage::Value { path, value } => {
            set_path(&mut doc, &paths[path % paths.len()], value.clone());
            toml::to_string(&doc).unwrap()
        }
        Damage::ExtraElement { path } => {
            // The array that holds the number, one element longer.
            let p = &paths[path % paths.len()];
            if let Some(pos) = p.iter().rposition(|k| k.starts_with('#')) {
                let mut at = &mut doc;
                for k in &p[..pos] {
                    at = match k.strip_prefix('#') {
                        Some(j) => &mut at.as_array_mut().unwrap()[j.parse::<usize>().unwrap()],
                        None => at.as_table_mut().unwrap().get_mut(k).unwrap(),
                    };
                }
                let a = at.as_array_mut().unwrap();
                let extra = a[0].clone();
                a.push(extra);
            }
            toml::to_string(&doc).unwrap()
        }
        Damage::Text { at, edit } => {
            let text = toml::to_string(&doc).unwrap();
            let mut b = text.into_bytes();
            let i = at % b.len();
            match edit % 6 {
                0 => {
                    b.remove(i);
                }
                1 => b.insert(i, b'['),
                2 => b.insert(i, b'='),
                3 => b.insert(i, b'"'),
                4 => b.truncate(i),
                _ => b[i] = b'\n',
            }
            String::from_utf8_lossy(&b).into_owned()
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 10_000, .. proptest::prelude::ProptestConfig::default() })]

    /// 10,000 damaged study files: each is refused in one line that names the file, or gives a
    /// study whose designs have a finite geometry and a mesh stiffness that is finite or a
    /// typed error. Never a panic.
    #[test]
    fn a_damaged_study_file_is_refused_in_one_line_or_gives_finite_designs(d in damage()) {
        let text = damaged(&d);
        match Study::from_toml_str(&text, std::path::Path::new("fuzzed.toml")) {
            Err(e) => {
                let m = e.to_string();
                proptest::prop_assert!(!m.trim().is_empty() && !m.trim().contains('\n'), "{d:?}: {m}");
                proptest::prop_assert!(m.contains("fuzzed.toml"), "{d:?}: {m}");
            }
            Ok(study) => {
                for design in &study.designs {
                    let p = &design.pair;
                    proptest::prop_assert!(p.contact_ratio.is_finite() && p.contact_ratio >= 1.0, "{d:?}");
                    proptest::prop_assert!(p.gears.iter().all(|g| g.tip_thickness.is_finite() && g.tip_thickness > 0.0), "{d:?}");
                    if let Ok(t) = hcr_explorer::study::designs::tvms(&study, design) {
                        let s = t.total_stats;
                        proptest::prop_assert!(s.mean.is_finite() && s.mean > 0.0 && s.max.is_finite(), "{d:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn a_saved_study_reads_back_as_the_same_study_with_an_added_design() {
    // The explorer saves what it compares: the study's sections as read and a design of the
    // user's (here the HCR pair at a 16° pressure angle).
    let mut study = Study::embedded_default().unwrap();
    let mut config = study.design("HCR").unwrap().config.clone();
    config.name = "HCR at 16 degrees".into();
    config.pressure_angle_deg = 16.0;
    config.paper = None;
    let mut text = study.to_toml().unwrap();
    let again = Study::from_toml_str(&text, std::path::Path::new("saved.toml")).unwrap();
    assert_eq!(again.to_config(), study.to_config());
    assert_eq!(again.run_settings, study.run_settings);
    assert_eq!(again.gearbox, study.gearbox);
    study.designs.push(hcr_explorer::study::Design {
        name: config.name.clone(),
        role: None,
        pair: config.to_gear_pair(std::path::Path::new("x")).unwrap(),
        relief: hcr_explorer::sim::relief::Relief::NONE,
        paper: None,
        config: config.clone(),
    });
    text = study.to_toml().unwrap();
    let again = Study::from_toml_str(&text, std::path::Path::new("saved.toml")).unwrap();
    assert_eq!(again.designs.len(), 3);
    let added = again.design("HCR at 16 degrees").unwrap();
    assert_eq!(added.config, config);
    assert_eq!(added.pair, study.designs[2].pair);
    // The paper's designs keep their roles; the added one stands for none.
    assert!(again.design("Standard").unwrap().role.is_some());
    assert!(added.role.is_none());
}
