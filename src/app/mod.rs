//! The explorer: its state, the egui panels and the frame (3D view + panels), shared by the
//! window ([`window`]) and the headless screenshot ([`headless`]).
//!
//! The state is in parts that each own theirs: the design editor ([`DesignEditor`]), the
//! designs compared ([`Comparison`]), the speed sweep ([`SweepView`]), the live run
//! ([`LiveRun`]), the view ([`ViewState`]) and the exports ([`ExportState`]). Panels
//! ([`panels`]) draw a part and return intents; [`App::apply`] is the one place that acts on
//! them, exhaustively. Nothing in a panel computes physics.

pub mod closeup;
pub mod design_map;
pub mod gfx;
pub mod headless;
pub mod limits;
pub mod map_panel;
pub mod panels;
pub mod window;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;

use crate::output::figures::{self, Curve, Figure, PeriodQuantity, SweepCurve};
use crate::runner::{
    Command, Event, Frame, RunConfig, RunId, RunInfo, RunnerHandle, SweepLane, SweepRequest,
};
use crate::sim::gearbox::{speed_grid, History, RunStatus, SteadyState};
use crate::sim::geometry::GearPair;
use crate::sim::harris::{
    default_bounds, harris_map_while, map_torques, optimise_relief, relief_family, HarrisMap,
    Objective, MAP_RELIEFS, MAP_TORQUES,
};
use crate::sim::relief::Relief;
use crate::sim::ste::LoadedContact;
use crate::sim::tvms::Tvms;
use crate::study::{PairConfig, PaperRole, ReliefConfig, Study};

pub use limits::{
    in_words, logarithmic_slider, slider_position, LimitedField, SliderLimit, LIMITED_FIELDS,
    LIMIT_SAMPLES,
};

/// What a panel asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Intent {
    /// Load the study's design `index` into the editor.
    SelectDesign(usize),
    /// Edit a copy of the design in the editor.
    SelectCustom,
    /// The editor's geometry changed; `restart`: and the slider was released (rebuild the run).
    DesignEdited {
        /// Restart the run with it.
        restart: bool,
    },
    /// The speed or a gearbox value changed; `restart`: and the slider was released.
    RunEdited {
        /// Restart the run with it.
        restart: bool,
    },
    /// Run or pause.
    SetRunning(bool),
    /// Slow motion factor.
    SetTimeScale(f64),
    /// Start the speed sweep of the compared designs.
    StartSweep,
    /// Cancel it.
    CancelSweep,
    /// Write a PNG of the window (the renderer does it: [`Followup::ExportPng`]).
    ExportPng,
    /// Write the plotted data as CSV.
    ExportCsv,
    /// Write each plot alone as a figure: PNG at the export's scale, SVG, and its CSV.
    ExportFigures,
    /// Add the design in the editor to the compared set under this name (the table gets a
    /// column, the sweep a curve).
    AddToComparison(String),
    /// Take the compared design of this index (one the user added) out of the set.
    RemoveDesign(usize),
    /// Make the compared design of this index the one the reductions are against.
    SetBaseline(usize),
    /// Write the study with every compared design to a study file in the export folder.
    SaveStudy,
    /// Open this study file in place of the current study (its designs compared).
    OpenStudy(PathBuf),
    /// Orbit the 3D view's camera by a mouse drag (points).
    Orbit(f32, f32),
    /// Zoom the 3D view (scroll points).
    Zoom(f32),
    /// Frame the 3D view again as it was chosen ([`ViewState::framing`]).
    ResetCamera,
    /// Frame the 3D view so (the mesh or the whole gearbox).
    Frame(Framing),
    /// Restart the simulation thread after a panic.
    RestartRunner,
    /// The editor's tip relief changed: the loaded contact follows at once (about 30 µs, so
    /// while a slider is dragged), the Harris map (on its own thread) with `map`, on
    /// release, and then the nonlinear mesh's run, which loads each pair with its relief.
    ReliefEdited {
        /// Recompute the Harris map too.
        map: bool,
    },
    /// Set the editor's relief to the one that minimises the STE peak to peak at the torque.
    OptimiseRelief,
    /// The design map panel was opened (the map is computed) or closed.
    MapOpen(bool),
    /// Show metric `i` of [`crate::study::map::METRICS`] on the design map.
    MapMetric(usize),
    /// Load the design map's cell at this pressure angle (°) and addendum coefficient into
    /// the editor.
    MapLoadCell {
        /// Pressure angle, degrees.
        alpha_deg: f64,
        /// Addendum coefficient.
        addendum: f64,
    },
}

/// What the frame's owner must do after [`App::apply`] (what needs the renderer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Followup {
    /// Nothing.
    None,
    /// Render the window offscreen and write it as PNG.
    ExportPng,
}

/// Which design the editor holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignChoice {
    /// The study's design of this index, as written.
    Study(usize),
    /// A user's variation.
    Custom,
}

/// The design being edited, its validation and its mesh stiffness, and the run's speed.
#[derive(Debug)]
pub struct DesignEditor {
    /// Which design.
    pub choice: DesignChoice,
    /// The design as edited (file units).
    pub params: PairConfig,
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Validated geometry of the edited design, or the message why not.
    pub geometry: Result<GearPair, String>,
    /// The last valid geometry (what runs).
    pub last_valid: Option<GearPair>,
    /// Mesh stiffness of the edited design (while valid).
    pub tvms: Option<Tvms>,
    /// Its loaded tooth contact with the editor's relief at the gearbox's torque.
    pub loaded: Option<LoadedContact>,
    /// Its Harris map (the relief's amounts scaled 0 to 2×, torques 0 to 2×).
    pub harris: Option<HarrisMap>,
    /// The Harris map being computed on its own thread ([`Self::reload`]), taken by
    /// [`App::pump`]; a newer reload drops it, which stops its thread.
    pub harris_pending: Option<PendingHarris>,
    /// Wakes the window when the Harris map is done (the runner's waker).
    wake: Wake,
    /// Why the relief cannot be used (too long for the path), if so.
    pub relief_error: Option<String>,
    /// The custom design while a study design is shown: "Custom" brings it back.
    pub custom: Option<PairConfig>,
    /// The valid ranges of the geometry sliders, in the order of [`LIMITED_FIELDS`].
    pub limits: [SliderLimit; LIMITED_FIELDS.len()],
}

impl DesignEditor {
    /// Name of the design shown.
    pub fn name(&self, study: &Study) -> String {
        match self.choice {
            DesignChoice::Study(i) => study
                .designs
                .get(i)
                .map_or_else(|| self.params.name.clone(), |d| d.name.clone()),
            // "custom from HCR" as it is; another name says that it is a custom design.
            DesignChoice::Custom if self.params.name.to_lowercase().starts_with("custom") => {
                self.params.name.clone()
            }
            DesignChoice::Custom => format!("Custom ({})", self.params.name),
        }
    }

    /// The warnings of the edited design, as `tvms` prints them: the geometry's and the mesh
    /// stiffness model's own (a thin tip, the Sainsot fit's range), and the ISO 6336
    /// cross-check outside its sanity band. Empty while the geometry fails a check.
    pub fn warnings(&self) -> Vec<String> {
        let Ok(pair) = &self.geometry else {
            return Vec::new();
        };
        let warnings = self.tvms.as_ref().map_or(&pair.warnings, |t| &t.warnings);
        let mut out: Vec<String> = warnings.iter().map(ToString::to_string).collect();
        if let Some(t) = &self.tvms {
            let iso = crate::sim::iso6336::iso6336(pair);
            out.extend(crate::sim::iso6336::band_warning(
                &iso,
                pair.spec.face_width,
                t.total_stats.mean,
            ));
        }
        out
    }

    /// The loaded contact of the edited design with its relief at `torque` (N·m), and with
    /// `map` its Harris map, on a thread of its own at a lower priority (25–55 ms of a core on
    /// the 2-core machine: on the window's thread it held back the frames and shared the cores
    /// with the steady state a release waits for); without, the map is dropped: it no longer
    /// matches.
    fn reload(&mut self, torque: f64, map: bool) {
        self.loaded = None;
        self.harris = None;
        self.harris_pending = None;
        self.relief_error = None;
        let (Ok(pair), Some(t)) = (&self.geometry, &self.tvms) else {
            return;
        };
        let relief = match self
            .params
            .relief
            .unwrap_or_default()
            .to_relief(pair.path_length() * 1e3)
        {
            Ok(r) => r,
            Err(e) => {
                self.relief_error = Some(e.to_string());
                return;
            }
        };
        match LoadedContact::compute(pair, t, &relief, torque) {
            Ok(c) => {
                if map {
                    self.harris_pending = Some(spawn_harris(
                        pair.clone(),
                        t.clone(),
                        relief_family(pair, &relief, c.ste.mean, MAP_RELIEFS),
                        map_torques(torque, MAP_TORQUES),
                        self.wake.0.clone(),
                    ));
                }
                self.loaded = Some(c);
            }
            Err(e) => self.relief_error = Some(e.to_string()),
        }
    }

    /// Takes the Harris map from its thread once it is done.
    fn take_harris(&mut self) {
        let Some(pending) = &self.harris_pending else {
            return;
        };
        match pending.rx.try_recv() {
            Ok(map) => {
                self.harris = map;
                self.harris_pending = None;
            }
            Err(crossbeam_channel::TryRecvError::Empty) => {}
            Err(crossbeam_channel::TryRecvError::Disconnected) => self.harris_pending = None,
        }
    }

    /// The sliders' limits for the design as it is: the first two (the panel's top sliders)
    /// always, those under "More geometry" with `all` (on a release: 6 × 160 geometries on
    /// every frame of a drag would slow it).
    fn update_limits(&mut self, all: bool) {
        for (k, (limit, f)) in self.limits.iter_mut().zip(&LIMITED_FIELDS).enumerate() {
            if all || k < 2 {
                limit.update(&self.params, f);
            }
        }
    }

    /// Validates the edited design and computes its mesh stiffness and loaded contact (under a
    /// millisecond), with `map` its Harris map too (on its own thread: on a slider's release).
    fn revalidate(&mut self, study: &Study, map: bool) {
        self.update_limits(map);
        self.geometry = self
            .params
            .to_gear_pair(std::path::Path::new("explorer"))
            .map_err(|e| in_words(&e.to_string()));
        if let Ok(pair) = &self.geometry {
            let options = study.mesh_stiffness.options();
            match Tvms::compute(pair, &options, study.mesh_stiffness.samples_per_cycle) {
                Ok(t) => {
                    self.tvms = Some(t);
                    self.last_valid = Some(pair.clone());
                }
                Err(e) => self.geometry = Err(e.to_string()),
            }
        }
        self.reload(study.gearbox.input_torque, map);
    }
}

/// A design of the study compared at the current speed and over the sweep.
#[derive(Debug, Clone)]
pub struct ComparedDesign {
    /// Its name.
    pub name: String,
    /// Which of the paper's designs it is, if any.
    pub role: Option<PaperRole>,
    /// Its mesh stiffness.
    pub tvms: Option<Tvms>,
    /// Its loaded tooth contact (its own relief, the gearbox's torque).
    pub loaded: Option<LoadedContact>,
    /// Its steady state at the current speed (None while computing).
    pub stats: Option<SteadyState>,
}

/// The study's designs side by side: the steady-state table and the stiffness plot.
#[derive(Debug, Clone, Default)]
pub struct Comparison {
    /// The designs, in the study's order.
    pub designs: Vec<ComparedDesign>,
    /// The one the others' reductions are against (the paper's standard design, else the
    /// first).
    pub baseline: usize,
    /// The speed of the table's steady states, rpm.
    pub speed_rpm: f64,
    /// The runner's sweep that fills the table.
    sweep_id: Option<u64>,
    /// What that sweep was asked for (a release that changes none of it keeps the table).
    requested: Vec<RunConfig>,
    /// The name typed for the next design added to the set.
    pub new_name: String,
    /// The study file typed for "Open".
    pub open_path: String,
    /// Designs from this index on are the user's (they can be removed).
    pub first_added: usize,
}

/// Live traces of the current run (bounded ring buffers).
#[derive(Debug, Clone, Default)]
pub struct Traces {
    /// Time, s.
    pub t: VecDeque<f64>,
    /// Mesh force, N.
    pub force: VecDeque<f64>,
    /// The output channels ([`RunInfo::channels`]), m/s².
    pub channels: Vec<VecDeque<f64>>,
}

/// The longest the window holds its frames for a release's result ([`App::holds_frames`]).
pub const FRAME_HOLD: std::time::Duration = std::time::Duration::from_millis(200);

/// Samples kept in the live traces.
pub const TRACE_LEN: usize = 1200;

/// The speed sweep shown in the sweep panel, per compared design.
#[derive(Debug, Clone, Default)]
pub struct SweepView {
    /// Sweep number of the runner.
    pub id: u64,
    /// Running.
    pub running: bool,
    /// Points done and total.
    pub progress: (usize, usize),
    /// (speed, DMF RMS) per design; None where there is no physical steady state.
    pub points: Vec<Vec<(f64, Option<f64>)>>,
    /// Predicted critical speeds (speed, label).
    pub critical: Vec<(f64, String)>,
    /// Speeds where the design is parametrically unstable (Floquet multiplier > 1), per design.
    pub unstable: Vec<Vec<f64>>,
    /// The first error of a failed point, shown in the panel.
    pub error: Option<String>,
    /// Speeds where the linear steady state separates the teeth (F_m < 0: not physical), per
    /// design; left out of the curve.
    pub separated: Vec<Vec<f64>>,
    /// With the nonlinear mesh: the down branch's (speed, DMF RMS) per design (the up branch is
    /// `points`); None where it has no stable periodic orbit.
    pub down: Vec<Vec<(f64, Option<f64>)>>,
    /// With the nonlinear mesh: the speeds where a branch jumped to another orbit, and whether
    /// it is the down branch, per design.
    pub jumps: Vec<Vec<(f64, bool)>>,
    /// The speeds without a value on a curve, with why (the command line's words), per design:
    /// (speed, on the down branch, why).
    pub failed: Vec<Vec<(f64, bool, String)>>,
}

impl SweepView {
    /// The jumps of design `d` as arrows (from, to) in (speed, DMF RMS): from the branch's
    /// previous speed (below for the up branch, above for the down branch) to the speed where
    /// it landed on another orbit; only where both ends have a value.
    pub fn jump_arrows(&self, d: usize) -> Vec<([f64; 2], [f64; 2])> {
        let (Some(jumps), Some(up), Some(down)) =
            (self.jumps.get(d), self.points.get(d), self.down.get(d))
        else {
            return Vec::new();
        };
        jumps
            .iter()
            .filter_map(|&(speed, is_down)| {
                let pts = if is_down { down } else { up };
                let i = pts.iter().position(|p| p.0 == speed)?;
                let j = if is_down { i + 1 } else { i.checked_sub(1)? };
                let (s0, v0) = *pts.get(j)?;
                Some(([s0, v0?], [speed, pts[i].1?]))
            })
            .collect()
    }

    /// Speeds where the up and down branches hold two different stable steady states (by more
    /// than 1 % in DMF RMS), per design.
    pub fn coexisting(&self) -> Vec<Vec<f64>> {
        self.points
            .iter()
            .zip(&self.down)
            .map(|(up, down)| {
                up.iter()
                    .filter_map(|&(s, u)| {
                        let d = down.iter().find(|x| x.0 == s)?.1?;
                        let u = u?;
                        ((u - d).abs() > crate::sim::gearbox::continuation::DIFFERENT * u.max(d))
                            .then_some(s)
                    })
                    .collect()
            })
            .collect()
    }
}

/// The run of the design in the editor: what the runner streams.
#[derive(Debug, Clone, Default)]
pub struct LiveRun {
    /// Current run id and what it is.
    pub run: Option<(RunId, RunInfo)>,
    /// Live traces.
    pub traces: Traces,
    /// Its steady state.
    pub stats: Option<SteadyState>,
    /// Its steady-state time history (one mesh period).
    pub history: Option<Box<History>>,
    /// The last scene frame.
    pub frame: Option<Frame>,
    /// The pair of the run that [`Self::frame`] belongs to: the one the 3D view draws.
    pub frame_pair: Option<Arc<GearPair>>,
    /// The last error (shown; the previous good state stays).
    pub error: Option<String>,
}

/// How the 3D view and the live plots show the run.
#[derive(Debug, Clone)]
pub struct ViewState {
    /// Displacement amplification of the 3D view.
    pub amplification: f64,
    /// Slow motion (simulated s per wall s).
    pub time_scale: f64,
    /// Running or paused.
    pub running: bool,
    /// The orbit camera (None: frame [`Self::framing`] at the next frame).
    pub camera: Option<crate::render::OrbitCamera>,
    /// What the 3D view frames when it starts and when a framing button is pressed.
    pub framing: Framing,
    /// The output channel of the acceleration plot and the table's rows.
    pub channel: usize,
    /// What the loaded-contact plot shows.
    pub ste_view: SteView,
    /// What the mesh close-up beside the 3D view shows.
    pub closeup: CloseupMode,
}

/// What the 3D view's camera frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Framing {
    /// The meshing teeth, close, from between the gears' front face and the bearings.
    #[default]
    Mesh,
    /// The whole gearbox: both shafts, the gears, bearings and pedestals.
    Gearbox,
}

impl Framing {
    /// The camera of this framing for `scene` in a view of `aspect` (width / height).
    pub fn camera(
        self,
        scene: &crate::scene::SceneData,
        aspect: f32,
    ) -> crate::render::OrbitCamera {
        use crate::render::{OrbitCamera, FOV_Y};
        match self {
            Framing::Mesh => OrbitCamera::mesh(scene.mesh_view.0, scene.mesh_view.1),
            // From the side and above, so that the shafts' length shows, just far enough for
            // the bounding sphere to fit the narrower of the view's two angles.
            Framing::Gearbox => {
                let half_y = 0.5 * FOV_Y;
                let half_x = ((0.5 * FOV_Y).tan() * aspect.max(0.05)).atan();
                OrbitCamera {
                    target: scene.bounds.0,
                    yaw: 0.85,
                    pitch: 0.35,
                    distance: scene.bounds.1 / half_y.min(half_x).sin(),
                }
            }
        }
    }
}

/// What the mesh close-up beside the 3D view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloseupMode {
    /// Nothing: the 3D view takes the whole centre.
    Off,
    /// The running design with its live contacts.
    Running,
    /// The study's Standard and HCR designs one above the other, at the run's angle.
    PaperPair,
}

/// What the loaded-contact plot shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SteView {
    /// The STE over one mesh cycle.
    Ste,
    /// The load share of one pair along the path of contact.
    Share,
}

/// Where exports go and what the last one did.
#[derive(Debug, Clone)]
pub struct ExportState {
    /// Where exports go.
    pub dir: PathBuf,
    /// The folder being browsed in the export-folder picker, while it is open.
    pub folder_picker: Option<PathBuf>,
    /// Status line (last export, etc.).
    pub status: String,
    /// Size of exported figures against their 1100 × 650 base.
    pub scale: f64,
}

/// How many designs of their own a user may add to the comparison.
pub const MAX_USER_DESIGNS: usize = 3;

/// Colour of the design being edited and of the live run in exported figures (the window's
/// [`panels::EDITED_COLOR`]).
pub const EDITED_RGB: (u8, u8, u8) = (40, 150, 60);

/// The whole state of the explorer.
pub struct App {
    /// The study (gearbox, settings, designs); the editor's gearbox values edit it.
    pub study: Study,
    /// The design editor.
    pub editor: DesignEditor,
    /// The designs compared.
    pub compare: Comparison,
    /// The speed sweep.
    pub sweep: SweepView,
    /// The speed sweep of the design in the editor, where it is a custom one that is not in
    /// the compared set (one design; empty otherwise). It starts when an edit is released.
    pub edited_sweep: SweepView,
    /// What that sweep was asked for (a release that changes none of it keeps it).
    edited_requested: Option<RunConfig>,
    /// That sweep, held back until the live run of the design has its steady state (the
    /// table's column, wanted first).
    edited_pending: Option<SweepRequest>,
    /// The live run.
    pub live: LiveRun,
    /// The view.
    pub view: ViewState,
    /// Exports.
    pub export: ExportState,
    /// The runner.
    pub runner: Option<RunnerHandle>,
    /// The design map of the edited design's neighbourhood.
    pub map: design_map::MapView,
    /// Sweep ids handed out so far (the runner numbers them in order).
    sweeps_started: u64,
    /// When a slider was last released with a new run or table asked for
    /// ([`Self::holds_frames`]).
    released_at: Option<std::time::Instant>,
    /// Tells the window that something arrived (the runner's and the map's threads call it).
    waker: Arc<dyn Fn() + Send + Sync>,
}

impl std::fmt::Debug for App {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("App")
            .field("choice", &self.editor.choice)
            .finish_non_exhaustive()
    }
}

fn waker_none() -> Box<dyn Fn() + Send + Sync> {
    Box::new(|| {})
}

impl App {
    /// The explorer on `study`, showing its design `design` (default: the one that stands for
    /// the paper's HCR design, else the first), with a runner whose waker is `waker`.
    pub fn new(
        study: Study,
        design: Option<&str>,
        speed_rpm: f64,
        waker: Option<Box<dyn Fn() + Send + Sync>>,
    ) -> anyhow::Result<Self> {
        let index = design
            .and_then(|n| {
                study
                    .designs
                    .iter()
                    .position(|d| d.name.eq_ignore_ascii_case(n))
            })
            .or_else(|| {
                study
                    .designs
                    .iter()
                    .position(|d| d.role == Some(PaperRole::Hcr))
            })
            .unwrap_or(0);
        let first = study
            .designs
            .get(index)
            .ok_or_else(|| anyhow::anyhow!("the study has no pairs"))?;
        let waker: Arc<dyn Fn() + Send + Sync> = Arc::from(waker.unwrap_or_else(waker_none));
        let w = waker.clone();
        let runner = RunnerHandle::spawn(Box::new(move || w()))?;
        let compare = Comparison {
            baseline: crate::study::baseline(&study.designs, |d| d.role)
                .and_then(|b| study.designs.iter().position(|d| d.name == b.name))
                .unwrap_or(0),
            designs: study
                .designs
                .iter()
                .map(|d| ComparedDesign {
                    name: d.name.clone(),
                    role: d.role,
                    tvms: crate::study::designs::tvms(&study, d).ok(),
                    loaded: None,
                    stats: None,
                })
                .collect(),
            speed_rpm,
            sweep_id: None,
            requested: Vec::new(),
            new_name: String::from("My design"),
            open_path: String::new(),
            first_added: study.designs.len(),
        };
        let n = study.designs.len();
        let mut app = Self {
            editor: DesignEditor {
                choice: DesignChoice::Study(index),
                params: first.config.clone(),
                speed_rpm,
                geometry: Err(String::new()),
                last_valid: None,
                tvms: None,
                loaded: None,
                harris: None,
                harris_pending: None,
                wake: Wake(waker.clone()),
                relief_error: None,
                custom: None,
                limits: Default::default(),
            },
            compare,
            sweep: SweepView::empty(n),
            edited_sweep: SweepView::default(),
            edited_requested: None,
            edited_pending: None,
            live: LiveRun::default(),
            view: ViewState {
                amplification: 300.0,
                time_scale: 2e-4,
                running: true,
                camera: None,
                framing: Framing::Mesh,
                channel: 0,
                ste_view: SteView::Ste,
                closeup: CloseupMode::Running,
            },
            export: ExportState {
                dir: PathBuf::from("."),
                folder_picker: None,
                status: String::new(),
                scale: 2.0,
            },
            runner: Some(runner),
            map: design_map::MapView::default(),
            sweeps_started: 0,
            released_at: None,
            waker,
            study,
        };
        app.sweep.critical = critical_marks(&app.study);
        app.editor.revalidate(&app.study, true);
        app.reload_compared();
        if let Some(r) = &app.runner {
            r.send(Command::SetTimeScale(app.view.time_scale));
        }
        app.reconfigure();
        Ok(app)
    }

    /// The compared designs' loaded contacts (each its own relief) at the gearbox's torque.
    fn reload_compared(&mut self) {
        let torque = self.study.gearbox.input_torque;
        for (c, d) in self.compare.designs.iter_mut().zip(&self.study.designs) {
            c.loaded = c
                .tvms
                .as_ref()
                .and_then(|t| LoadedContact::compute(&d.pair, t, &d.relief, torque).ok());
        }
    }

    /// Whether the editor holds something other than a study design as written (a custom
    /// geometry or an edited relief): its loaded contact is then drawn beside the study's.
    pub fn editor_differs(&self) -> bool {
        match self.editor.choice {
            DesignChoice::Custom => true,
            DesignChoice::Study(i) => self
                .study
                .designs
                .get(i)
                .is_none_or(|d| d.config != self.editor.params),
        }
    }

    /// The editor's loaded contact where the editor holds the running design (so the 3D view
    /// may show its shares and relief zones).
    pub fn running_loaded(&self) -> Option<&LoadedContact> {
        let pair = self.live.frame_pair.as_ref()?;
        self.editor
            .loaded
            .as_ref()
            .filter(|_| self.editor.geometry.as_ref().is_ok_and(|g| g == &**pair))
    }

    /// Name of the design in the editor.
    pub fn design_name(&self) -> String {
        self.editor.name(&self.study)
    }

    fn run_config(
        &self,
        name: &str,
        pair: &GearPair,
        relief: &Relief,
        speed_rpm: f64,
    ) -> RunConfig {
        // Only the nonlinear mesh carries the relief: with the linear one a relief edit does
        // not rebuild the design.
        let nonlinear = self.study.gearbox.contact == crate::sim::gearbox::ContactLaw::Nonlinear;
        RunConfig {
            name: name.to_string(),
            pair: pair.clone(),
            gearbox: self.study.gearbox.clone(),
            stiffness: self.study.mesh_stiffness.options(),
            samples_per_cycle: self.study.mesh_stiffness.samples_per_cycle,
            settings: self.study.run_settings,
            speed_rpm,
            relief: if nonlinear { *relief } else { Relief::NONE },
        }
    }

    /// The editor's valid relief for `pair` (none where it does not fit the path).
    fn editor_relief(&self, pair: &GearPair) -> Relief {
        self.editor
            .params
            .relief
            .unwrap_or_default()
            .to_relief(pair.path_length() * 1e3)
            .unwrap_or(Relief::NONE)
    }

    /// One configuration per compared design, in their order.
    fn compared_configs(&self, speed: f64) -> Vec<RunConfig> {
        self.study
            .designs
            .iter()
            .map(|d| self.run_config(&d.name, &d.pair, &d.relief, speed))
            .collect()
    }

    /// Restarts the run with the editor's last valid design, and the table at its speed.
    fn reconfigure(&mut self) {
        if self.editor.geometry.is_err() {
            // A design that fails a check is not compared: its sweep ends.
            self.sweep_edited();
            return;
        }
        let Some(runner) = &self.runner else { return };
        let Some(pair) = self.editor.last_valid.clone() else {
            return;
        };
        let speed = self.editor.speed_rpm;
        let relief = self.editor_relief(&pair);
        runner.configure(self.run_config(&self.design_name(), &pair, &relief, speed));
        self.live.stats = None;
        self.live.history = None;
        // The edited design (where it is not one compared) gets its own sweep.
        self.sweep_edited();
        let Some(runner) = &self.runner else { return };
        // The table holds the study's designs: an edit of the run's design leaves it as it is.
        let designs = self.compared_configs(speed);
        if designs == self.compare.requested {
            return;
        }
        for d in &mut self.compare.designs {
            d.stats = None;
        }
        self.compare.speed_rpm = speed;
        self.sweeps_started += 1;
        runner.send(Command::StartSweep(SweepRequest {
            id: self.sweeps_started,
            designs: designs.clone(),
            speeds: vec![speed],
            lane: SweepLane::Table,
        }));
        self.compare.requested = designs;
        self.compare.sweep_id = Some(self.sweeps_started);
    }

    /// The editor's design where it is a custom one that no compared design equals (its
    /// geometry valid): the table's and the sweep's extra column and curve.
    pub fn edited_uncompared(&self) -> Option<(GearPair, Relief)> {
        if self.editor.choice != DesignChoice::Custom {
            return None;
        }
        let pair = self.editor.geometry.as_ref().ok()?;
        let relief = self.editor_relief(pair);
        // The same dynamics as a compared design (the linear mesh runs no relief): that one.
        let config = self.run_config("", pair, &relief, 0.0);
        let compared = self
            .study
            .designs
            .iter()
            .any(|d| self.run_config("", &d.pair, &d.relief, 0.0) == config);
        (!compared).then(|| (pair.clone(), relief))
    }

    /// Where the edited design changed (its design, gearbox or settings): ends its sweep
    /// and holds a new one back until the live run's steady state is in
    /// ([`Self::start_edited_sweep`]); where the editor no longer holds an uncompared custom
    /// design, only ends it.
    fn sweep_edited(&mut self) {
        let s = &self.study.sweep;
        let wanted = self.edited_uncompared().map(|(pair, relief)| {
            self.run_config(&self.design_name(), &pair, &relief, s.speed_min_rpm)
        });
        if wanted == self.edited_requested {
            return;
        }
        let Some(runner) = &self.runner else { return };
        // An empty request cancels the lane's running sweep and starts nothing.
        self.sweeps_started += 1;
        runner.send(Command::StartSweep(SweepRequest {
            id: self.sweeps_started,
            designs: Vec::new(),
            speeds: Vec::new(),
            lane: SweepLane::Edited,
        }));
        let speeds = speed_grid(s.speed_min_rpm, s.speed_max_rpm, s.speed_step_rpm);
        self.edited_sweep = match &wanted {
            Some(_) => SweepView {
                running: true,
                progress: (0, speeds.len()),
                ..SweepView::empty(1)
            },
            None => SweepView::default(),
        };
        self.edited_pending = wanted.clone().map(|c| SweepRequest {
            id: 0,
            designs: vec![c],
            speeds,
            lane: SweepLane::Edited,
        });
        self.edited_requested = wanted;
    }

    /// Sends the edited design's held-back sweep (the live run's steady state is in, or the
    /// run failed).
    fn start_edited_sweep(&mut self) {
        let (Some(mut req), Some(runner)) = (self.edited_pending.take(), &self.runner) else {
            return;
        };
        self.sweeps_started += 1;
        req.id = self.sweeps_started;
        runner.send(Command::StartSweep(req));
        self.edited_sweep.id = self.sweeps_started;
    }

    /// The table's column of the edited design (where [`Self::edited_uncompared`]): its name
    /// and the live run's steady state, where that run is this design at the table's speed.
    pub fn edited_column(&self) -> Option<(String, Option<&SteadyState>)> {
        let (pair, _) = self.edited_uncompared()?;
        let name = self.design_name();
        // The run of the design as it is now (not the last release's while a slider is
        // dragged) at the table's speed: else pending.
        let stats = match (&self.live.run, &self.live.stats) {
            (Some((_, info)), Some(s))
                if *info.pair == pair && (info.speed_rpm - self.compare.speed_rpm).abs() < 1e-9 =>
            {
                Some(s)
            }
            _ => None,
        };
        Some((name, stats))
    }

    /// The edited design's sweep where it is of the design as it is now (while a slider is
    /// dragged it is the last release's: not shown).
    pub fn edited_sweep_shown(&self) -> Option<&SweepView> {
        let (pair, relief) = self.edited_uncompared()?;
        let now = self.run_config(
            &self.design_name(),
            &pair,
            &relief,
            self.study.sweep.speed_min_rpm,
        );
        (self.edited_requested.as_ref() == Some(&now)).then_some(&self.edited_sweep)
    }

    /// Makes the design shown the start of a custom one.
    fn begin_custom(&mut self) {
        self.editor.choice = DesignChoice::Custom;
        self.editor.params.name = format!("custom from {}", self.editor.params.name);
    }

    /// Acts on an intent: the one place that does. Returns what needs the renderer.
    pub fn apply(&mut self, intent: Intent) -> Followup {
        if matches!(
            intent,
            Intent::DesignEdited { restart: true } | Intent::RunEdited { restart: true }
        ) {
            self.released_at = Some(std::time::Instant::now());
        }
        match intent {
            Intent::SelectDesign(i) => {
                if let Some(d) = self.study.designs.get(i) {
                    if self.editor.choice == DesignChoice::Custom {
                        // Kept for "Custom" to bring back.
                        self.editor.custom = Some(self.editor.params.clone());
                    }
                    self.editor.choice = DesignChoice::Study(i);
                    self.editor.params = d.config.clone();
                    self.editor.revalidate(&self.study, false);
                    self.editor.update_limits(true);
                    self.reconfigure();
                    // The Harris map (on its own thread) once the runner has the new design.
                    self.editor.reload(self.study.gearbox.input_torque, true);
                    self.refresh_map(false);
                }
            }
            Intent::SelectCustom => {
                if self.editor.choice != DesignChoice::Custom {
                    match self.editor.custom.take() {
                        // The custom design the user left: back as it was, and running.
                        Some(c) => {
                            self.editor.choice = DesignChoice::Custom;
                            self.editor.params = c;
                            self.editor.revalidate(&self.study, false);
                            self.editor.update_limits(true);
                            self.reconfigure();
                            self.editor.reload(self.study.gearbox.input_torque, true);
                            self.refresh_map(false);
                        }
                        None => self.begin_custom(),
                    }
                }
            }
            Intent::DesignEdited { restart } => {
                if let DesignChoice::Study(_) = self.editor.choice {
                    // A new custom design from the one shown (it replaces a kept one).
                    self.editor.custom = None;
                    self.begin_custom();
                }
                // The stiffness plot follows a slider at once; the dynamics on release, and
                // the Harris map (on its own thread) once the runner has the new design.
                self.editor.revalidate(&self.study, false);
                if restart {
                    self.editor.update_limits(true);
                    self.reconfigure();
                    self.editor.reload(self.study.gearbox.input_torque, true);
                    self.refresh_map(false);
                }
            }
            Intent::RunEdited { restart } => {
                if restart {
                    // Where the torque changed, the loaded contacts with it (the Harris map
                    // costs 25–55 ms of a core: not on every speed change).
                    let torque = self.study.gearbox.input_torque;
                    if self
                        .editor
                        .loaded
                        .as_ref()
                        .is_some_and(|l| l.torque != torque)
                    {
                        self.editor.reload(torque, true);
                    }
                    if self
                        .compare
                        .designs
                        .iter()
                        .any(|d| d.loaded.as_ref().is_some_and(|l| l.torque != torque))
                    {
                        self.reload_compared();
                    }
                    self.reconfigure();
                }
            }
            Intent::ReliefEdited { map } => {
                self.editor.reload(self.study.gearbox.input_torque, map);
                if map {
                    // The design map's STE and dynamics carry the relief.
                    self.refresh_map(false);
                }
                // On release the nonlinear mesh's run restarts with the new relief.
                if map && self.study.gearbox.contact == crate::sim::gearbox::ContactLaw::Nonlinear {
                    self.reconfigure();
                }
            }
            Intent::OptimiseRelief => self.optimise_relief(),
            Intent::MapOpen(open) => {
                if open {
                    self.map.open = true;
                    self.refresh_map(false);
                } else {
                    self.map.close();
                }
            }
            Intent::MapMetric(i) => {
                if i < crate::study::map::METRICS.len() {
                    self.map.metric = i;
                }
            }
            Intent::MapLoadCell {
                alpha_deg,
                addendum,
            } => {
                self.editor.params.pressure_angle_deg = alpha_deg;
                self.editor.params.addendum_coefficient = addendum;
                return self.apply(Intent::DesignEdited { restart: true });
            }
            Intent::SetRunning(r) => {
                self.view.running = r;
                self.send(Command::SetRunning(r));
            }
            Intent::SetTimeScale(s) => {
                self.view.time_scale = s;
                self.send(Command::SetTimeScale(s));
            }
            Intent::StartSweep => self.start_sweep(),
            Intent::CancelSweep => self.send(Command::CancelSweep),
            Intent::ExportPng => return Followup::ExportPng,
            Intent::ExportCsv => self.export_csv(),
            Intent::ExportFigures => self.export_figures(),
            Intent::AddToComparison(name) => {
                self.export.status = match self.add_to_comparison(&name) {
                    Ok(()) => format!("\"{}\" added to the comparison", name.trim()),
                    Err(e) => e,
                };
            }
            Intent::RemoveDesign(i) => self.remove_design(i),
            Intent::SetBaseline(i) => {
                if i < self.compare.designs.len() {
                    self.compare.baseline = i;
                }
            }
            Intent::SaveStudy => self.save_study(),
            Intent::OpenStudy(path) => self.open_study(&path),
            Intent::Orbit(dx, dy) => {
                if let Some(c) = self.view.camera.as_mut() {
                    c.drag(dx, dy);
                }
            }
            Intent::Zoom(s) => {
                if let Some(c) = self.view.camera.as_mut() {
                    c.zoom(s);
                }
            }
            Intent::ResetCamera => self.view.camera = None,
            Intent::Frame(f) => {
                self.view.framing = f;
                self.view.camera = None;
            }
            Intent::RestartRunner => self.restart_runner(),
        }
        Followup::None
    }

    /// The relief of least STE peak to peak for the editor's design at the torque (both
    /// shapes, amounts up to 4 × the unmodified mean STE, lengths up to half the path).
    fn optimise_relief(&mut self) {
        let torque = self.study.gearbox.input_torque;
        let (found, path_mm) = {
            let (Ok(pair), Some(t)) = (&self.editor.geometry, &self.editor.tvms) else {
                return;
            };
            let Ok(plain) = LoadedContact::compute(pair, t, &Relief::NONE, torque) else {
                return;
            };
            let bounds = default_bounds(pair, plain.ste.mean);
            (
                optimise_relief(pair, t, torque, &bounds, Objective::PeakToPeak),
                pair.path_length() * 1e3,
            )
        };
        match found {
            Ok(o) => {
                // Rounded to what the sliders show (0.01 µm, 0.01 mm).
                let mut c = ReliefConfig::from_relief(&o.relief);
                for v in [
                    &mut c.pinion_um,
                    &mut c.pinion_length_mm,
                    &mut c.gear_um,
                    &mut c.gear_length_mm,
                ] {
                    *v = (*v * 100.0).round() / 100.0;
                }
                c.pinion_length_mm = c.pinion_length_mm.min(path_mm);
                c.gear_length_mm = c.gear_length_mm.min(path_mm);
                self.editor.params.relief = Some(c);
                self.editor.reload(torque, true);
                self.refresh_map(false);
            }
            Err(e) => self.editor.relief_error = Some(e.to_string()),
        }
    }

    fn send(&self, c: Command) {
        if let Some(r) = &self.runner {
            r.send(c);
        }
    }

    fn start_sweep(&mut self) {
        let Some(runner) = &self.runner else { return };
        let s = &self.study.sweep;
        let speeds = speed_grid(s.speed_min_rpm, s.speed_max_rpm, s.speed_step_rpm);
        self.sweeps_started += 1;
        runner.send(Command::StartSweep(SweepRequest {
            id: self.sweeps_started,
            designs: self.compared_configs(s.speed_min_rpm),
            speeds,
            lane: SweepLane::Speed,
        }));
        let n = self.compare.designs.len();
        self.sweep = SweepView {
            id: self.sweeps_started,
            running: true,
            critical: std::mem::take(&mut self.sweep.critical),
            ..SweepView::empty(n)
        };
    }

    fn restart_runner(&mut self) {
        self.runner = None;
        let w = self.waker.clone();
        match RunnerHandle::spawn(Box::new(move || w())) {
            Ok(r) => {
                self.runner = Some(r);
                self.live.error = None;
                self.compare.requested.clear();
                // The edited design's sweep went with the old runner: asked for again.
                self.edited_requested = None;
                self.edited_pending = None;
                self.edited_sweep = SweepView::default();
                self.reconfigure();
            }
            Err(e) => self.live.error = Some(format!("cannot start the simulation thread: {e}")),
        }
    }

    /// Starts the design map about the edited design where the panel is open and the map
    /// shown is not about it (another value of its two variables only moves the marker).
    fn refresh_map(&mut self, force: bool) {
        let design = match &self.editor.geometry {
            Ok(pair) => self
                .editor
                .params
                .relief_of(pair, std::path::Path::new("explorer"))
                .ok()
                .map(|relief| crate::study::Design {
                    name: self.editor.params.name.clone(),
                    role: None,
                    pair: pair.clone(),
                    relief,
                    paper: None,
                    config: self.editor.params.clone(),
                }),
            Err(_) => None,
        };
        self.map
            .refresh(&self.study, &self.editor.params, design, &self.waker, force);
    }

    /// Whether the window, woken by the runner, waits for a slider release's result instead
    /// of drawing: for at most [`FRAME_HOLD`] after the release, while the steady state it
    /// asked for (the run's, the table's) is not in. On a software rasteriser a frame takes
    /// both cores for about 30 ms, and the computation the release waits for shares them
    /// (on the 2-core machine it ran about half as fast while frames were drawn). The window
    /// draws one frame after the release (it marks the numbers pending), and input draws at
    /// once; an error from the run ends the hold.
    pub fn holds_frames(&self) -> bool {
        self.released_at.is_some_and(|t| t.elapsed() < FRAME_HOLD)
            && self.live.error.is_none()
            && (self.live.stats.is_none() || self.compare.designs.iter().any(|d| d.stats.is_none()))
    }

    /// When a held frame is due at the latest ([`Self::holds_frames`]).
    pub fn hold_ends(&self) -> Option<std::time::Instant> {
        self.released_at.map(|t| t + FRAME_HOLD)
    }

    /// Takes what the runner sent: events (stale ones dropped by run id) and the newest frame.
    pub fn pump(&mut self) {
        self.map.pump();
        self.editor.take_harris();
        let Some(runner) = &self.runner else { return };
        let current = runner.current_run();
        let events = runner.drain_events();
        let frame = runner.take_frame();
        let alive = runner.is_alive();
        for e in events {
            match e {
                Event::Started { run_id, info } if run_id == current => {
                    self.live.traces = Traces {
                        channels: vec![VecDeque::new(); info.channels.len()],
                        ..Traces::default()
                    };
                    if self.view.channel >= info.channels.len() {
                        self.view.channel = 0;
                    }
                    self.live.run = Some((run_id, info));
                    self.live.error = None;
                }
                Event::Samples { run_id, batch } if run_id == current => {
                    let tr = &mut self.live.traces;
                    tr.t.extend(batch.t.iter());
                    tr.force.extend(batch.force.iter());
                    for (q, b) in tr.channels.iter_mut().zip(batch.channels.iter()) {
                        q.extend(b.iter());
                    }
                    while tr.t.len() > TRACE_LEN {
                        tr.t.pop_front();
                        tr.force.pop_front();
                        for q in tr.channels.iter_mut() {
                            q.pop_front();
                        }
                    }
                }
                Event::Stats {
                    run_id,
                    steady,
                    history,
                } if run_id == current => {
                    self.live.stats = Some(steady);
                    self.live.history = history;
                    self.start_edited_sweep();
                }
                Event::Failed { run_id, error } if run_id == current => {
                    self.live.error = Some(error.to_string());
                    self.start_edited_sweep();
                }
                Event::SweepPoint {
                    sweep_id,
                    point,
                    done,
                    total,
                } => {
                    if Some(sweep_id) == self.compare.sweep_id {
                        if let (Ok(s), Some(d)) =
                            (point.result, self.compare.designs.get_mut(point.design))
                        {
                            d.stats = Some(s);
                        }
                    } else if sweep_id == self.sweep.id {
                        self.sweep.add(point, done, total);
                    } else if sweep_id == self.edited_sweep.id {
                        self.edited_sweep.add(point, done, total);
                    }
                }
                Event::SweepFinished { sweep_id, .. } if sweep_id == self.sweep.id => {
                    self.sweep.running = false
                }
                Event::SweepFinished { sweep_id, .. } if sweep_id == self.edited_sweep.id => {
                    self.edited_sweep.running = false
                }
                Event::SweepFailed { sweep_id, error } => {
                    if sweep_id == self.sweep.id {
                        self.sweep.running = false;
                        self.sweep.error = Some(error.to_string());
                    } else if sweep_id == self.edited_sweep.id {
                        self.edited_sweep.running = false;
                        self.edited_sweep.error = Some(error.to_string());
                    } else if Some(sweep_id) == self.compare.sweep_id {
                        self.live.error = Some(error.to_string());
                    }
                }
                Event::Panicked { message } => {
                    self.live.error = Some(format!(
                        "the simulation thread stopped: {message}. Press \"Restart simulation\"."
                    ));
                }
                _ => {}
            }
        }
        // A frame is drawn with the pair of its own run (known once its Started event is in).
        if let (Some(f), Some((id, info))) = (frame, &self.live.run) {
            if f.run_id == current && f.run_id == *id {
                self.live.frame_pair = Some(info.pair.clone());
                self.live.frame = Some(f);
            }
        }
        if !alive && self.live.error.is_none() {
            self.live.error =
                Some("the simulation thread stopped. Press \"Restart simulation\".".into());
        }
    }

    fn export_csv(&mut self) {
        let path = self
            .export
            .dir
            .join(export_name(&self.design_name(), "csv"));
        self.export.status =
            match crate::output::write::write_atomic(&path, self.plotted_csv().as_bytes()) {
                Ok(()) => format!("wrote {}", path.display()),
                Err(e) => format!("export failed: {e:#}"),
            };
    }

    /// Adds the editor's design to the compared set as `name`: refused (with the reason) when
    /// its geometry fails a check, the name is empty or taken, or the user's designs already
    /// number [`MAX_USER_DESIGNS`].
    pub fn add_to_comparison(&mut self, name: &str) -> Result<(), String> {
        let name = name.trim();
        if name.is_empty() {
            return Err("give the design a name first".into());
        }
        if self.study.design(name).is_some() {
            return Err(format!("a compared design is already called \"{name}\""));
        }
        if self.study.designs.len() - self.compare.first_added >= MAX_USER_DESIGNS {
            return Err(format!(
                "the comparison holds {MAX_USER_DESIGNS} designs of yours already: remove one \
                 first"
            ));
        }
        let pair = self
            .editor
            .geometry
            .clone()
            .map_err(|e| format!("the design in the editor cannot be added: {e}"))?;
        let mut config = self.editor.params.clone();
        config.name = name.to_string();
        // Not one of the paper's designs, whatever it was edited from.
        config.paper = None;
        let relief = self.editor_relief(&pair);
        let design = crate::study::Design {
            name: name.to_string(),
            role: None,
            pair,
            relief,
            paper: None,
            config,
        };
        self.compare.designs.push(ComparedDesign {
            name: design.name.clone(),
            role: None,
            tvms: self.editor.tvms.clone(),
            loaded: self.editor.loaded.clone(),
            stats: None,
        });
        self.study.designs.push(design);
        self.designs_changed();
        Ok(())
    }

    /// Takes compared design `i` out of the set, if it is one the user added (the study's own
    /// stay).
    fn remove_design(&mut self, i: usize) {
        let added = self.study.designs.len() - self.first_user_design();
        if i < self.first_user_design() || added == 0 || i >= self.study.designs.len() {
            return;
        }
        self.study.designs.remove(i);
        self.compare.designs.remove(i);
        if self.compare.baseline == i || self.compare.baseline >= self.compare.designs.len() {
            self.compare.baseline = crate::study::baseline(&self.study.designs, |d| d.role)
                .and_then(|b| self.study.designs.iter().position(|d| d.name == b.name))
                .unwrap_or(0);
        } else if self.compare.baseline > i {
            self.compare.baseline -= 1;
        }
        match self.editor.choice {
            DesignChoice::Study(j) if j == i => self.editor.choice = DesignChoice::Custom,
            DesignChoice::Study(j) if j > i => self.editor.choice = DesignChoice::Study(j - 1),
            _ => {}
        }
        self.designs_changed();
    }

    /// The index of the first design the user added (the study's own come first).
    fn first_user_design(&self) -> usize {
        self.compare.first_added
    }

    /// After the set of compared designs changed: the critical speeds, the table at the
    /// current speed and (where one was run) the sweep, for every design.
    fn designs_changed(&mut self) {
        self.sweep.critical = critical_marks(&self.study);
        self.compare.requested.clear();
        self.compare.sweep_id = None;
        let swept = self.sweep.running || self.sweep.points.iter().any(|p| !p.is_empty());
        if swept {
            self.start_sweep();
        } else {
            self.sweep = SweepView {
                critical: std::mem::take(&mut self.sweep.critical),
                ..SweepView::empty(self.compare.designs.len())
            };
        }
        self.reconfigure();
    }

    /// Writes the study, with every compared design, as a study file in the export folder
    /// (`hcr-explorer --config FILE` opens it again).
    fn save_study(&mut self) {
        let path = self
            .export
            .dir
            .join(format!("hcr-explorer-study-{}.toml", stamp()));
        self.export.status = match self.study.to_toml() {
            Ok(text) => {
                let text = format!(
                    "# Saved by hcr-explorer: the study and every design compared in the \
                     window.\n# Open it again with: hcr-explorer --config {}\n\n{text}",
                    path.display()
                );
                match crate::output::write::write_atomic(&path, text.as_bytes()) {
                    Ok(()) => format!("wrote {}", path.display()),
                    Err(e) => format!("save failed: {e:#}"),
                }
            }
            Err(e) => format!("save failed: {e}"),
        };
    }

    /// Opens the study file at `path` in place of the current study: its designs become the
    /// compared set (the paper's roles as the file gives them) and the run starts on its HCR
    /// design, else its first; the view and the export folder stay. A file that does not load
    /// leaves everything as it was and says why.
    fn open_study(&mut self, path: &std::path::Path) {
        let study = match Study::from_file(path) {
            Ok(s) => s,
            Err(e) => {
                self.export.status = format!("cannot open the study: {e}");
                return;
            }
        };
        let w = self.waker.clone();
        match App::new(
            study,
            None,
            self.editor.speed_rpm,
            Some(Box::new(move || w())),
        ) {
            Ok(mut app) => {
                app.view = self.view.clone();
                app.export = self.export.clone();
                app.export.status = format!("opened {}", path.display());
                app.waker = self.waker.clone();
                if self.sweep.running || self.sweep.points.iter().any(|p| !p.is_empty()) {
                    app.start_sweep();
                }
                *self = app;
            }
            Err(e) => self.export.status = format!("cannot open the study: {e:#}"),
        }
    }

    /// Each plot of the window alone, as `figure` draws it from the command line: the mesh
    /// stiffness of the compared designs (and the edited one), one steady-state mesh period of
    /// the running design (mesh force, and the acceleration channel shown), and the sweep.
    pub fn figures(&self) -> Vec<(&'static str, Figure)> {
        let edited = EDITED_RGB;
        let mut out = Vec::new();
        let mut curves: Vec<Curve<'_, Tvms>> = self
            .compare
            .designs
            .iter()
            .enumerate()
            .filter_map(|(i, d)| {
                d.tvms.as_ref().map(|t| Curve {
                    name: &d.name,
                    color: figures::design_rgb(i),
                    data: t,
                })
            })
            .collect();
        let name = self.design_name();
        if self.editor.choice == DesignChoice::Custom {
            if let (Some(t), Ok(_)) = (&self.editor.tvms, &self.editor.geometry) {
                curves.push(Curve {
                    name: &name,
                    color: edited,
                    data: t,
                });
            }
        }
        out.push(("stiffness", figures::stiffness(&curves)));
        if let (Some(h), Some((_, info))) = (&self.live.history, &self.live.run) {
            let curve = [Curve {
                name: &info.name,
                color: edited,
                data: &**h,
            }];
            out.push((
                "dmf",
                figures::period(&curve, PeriodQuantity::MeshForce, info.speed_rpm),
            ));
            if let Some(ch) = info.channels.get(self.view.channel) {
                out.push((
                    "accel",
                    figures::period(
                        &curve,
                        PeriodQuantity::Acceleration(self.view.channel, ch),
                        info.speed_rpm,
                    ),
                ));
            }
        }
        let curve_of = |view: &SweepView, d: usize, pts: &[(f64, Option<f64>)]| SweepCurve {
            points: pts
                .iter()
                .map(|&(speed, v)| (speed, v.ok_or_else(|| view.gap_reason(d, speed))))
                .collect(),
        };
        // The edited design's own sweep, where it is not one compared.
        let edited_data = self
            .edited_sweep_shown()
            .and_then(|v| v.points.first())
            .filter(|pts| !pts.is_empty())
            .map(|pts| curve_of(&self.edited_sweep, 0, pts));
        if self.sweep.points.iter().any(|p| !p.is_empty()) || edited_data.is_some() {
            let data: Vec<SweepCurve> = self
                .sweep
                .points
                .iter()
                .enumerate()
                .map(|(d, pts)| curve_of(&self.sweep, d, pts))
                .collect();
            let mut curves: Vec<_> = self
                .compare
                .designs
                .iter()
                .zip(&data)
                .enumerate()
                .filter(|(_, (_, c))| !c.points.is_empty())
                .map(|(i, (d, c))| Curve {
                    name: &d.name,
                    color: figures::design_rgb(i),
                    data: c,
                })
                .collect();
            if let Some(c) = &edited_data {
                curves.push(Curve {
                    name: &name,
                    color: edited,
                    data: c,
                });
            }
            out.push(("sweep", figures::sweep(&curves, &self.sweep.critical)));
        }
        out
    }

    /// Writes [`Self::figures`] into the export folder: each as PNG at the export's scale, as
    /// SVG and as CSV, all or none.
    fn export_figures(&mut self) {
        let design = self.design_name();
        let stamp = stamp();
        let scale = self.export.scale;
        let mut files = Vec::new();
        let result = (|| -> anyhow::Result<()> {
            for (plot, figure) in self.figures() {
                let stem = format!("hcr-explorer-{}-{plot}-{stamp}", file_stem(&design));
                let (w, h) = figures::BASE_SIZE;
                let png = crate::output::plot::render_png_scaled(&figure.plot, w, h, scale)?;
                let svg = crate::output::plot::render_svg(&figure.plot, w, h, 1.0)?;
                let dir = &self.export.dir;
                files.push((dir.join(format!("{stem}.png")), png));
                files.push((dir.join(format!("{stem}.svg")), svg.into_bytes()));
                files.push((dir.join(format!("{stem}.csv")), figure.csv.into_bytes()));
            }
            crate::output::write::write_set(&files)
        })();
        self.export.status = match result {
            Ok(()) => format!(
                "wrote {} figures ({} files) to {}",
                files.len() / 3,
                files.len(),
                self.export.dir.display()
            ),
            Err(e) => format!("export failed: {e:#}"),
        };
    }

    /// The plotted data (mesh stiffness curves, loaded contacts, live traces, the sweep's
    /// curves with the edited design's while it is shown) as CSV with units in the headers.
    pub fn plotted_csv(&self) -> String {
        use figures::Rows;
        let mut stiffness = Rows::new(&[
            "design",
            "pinion_angle_deg",
            "k_total_n_per_mm",
            "pairs_in_contact",
        ]);
        let edited = self.editor.tvms.as_ref().map(|t| ("edited".to_string(), t));
        let designs = self
            .compare
            .designs
            .iter()
            .filter_map(|d| d.tvms.as_ref().map(|t| (d.name.clone(), t)))
            .chain(edited);
        for (name, t) in designs {
            for r in &t.regions {
                for i in 0..r.len() {
                    stiffness.row(&[
                        name.clone(),
                        format!(
                            "{:.5}",
                            crate::units::rad_to_deg(r.sigma(i) / t.pinion_base_radius)
                        ),
                        format!("{:.1}", crate::units::n_per_m_to_n_per_mm(r.total[i])),
                        r.pairs.to_string(),
                    ]);
                }
            }
        }
        let mut loaded = Rows::new(&[
            "design",
            "torque_nm",
            "pinion_angle_deg",
            "ste_um",
            "pair",
            "s_mm",
            "gap_um",
            "force_n",
            "share",
        ]);
        let edited = self
            .editor_differs()
            .then_some(self.editor.loaded.as_ref())
            .flatten()
            .zip(self.editor.tvms.as_ref())
            .map(|(l, t)| (format!("{} (editor)", self.editor.params.name), l, t));
        let contacts = self
            .compare
            .designs
            .iter()
            .filter_map(|d| Some((d.name.clone(), d.loaded.as_ref()?, d.tvms.as_ref()?)))
            .chain(edited);
        for (name, l, t) in contacts {
            for p in &l.positions {
                for (j, q) in p.pairs.iter().enumerate() {
                    loaded.row(&[
                        name.clone(),
                        format!("{:.3}", l.torque),
                        format!(
                            "{:.5}",
                            crate::units::rad_to_deg(p.sigma / t.pinion_base_radius)
                        ),
                        format!("{:.6}", p.ste * 1e6),
                        (j + 1).to_string(),
                        format!("{:.5}", q.s * 1e3),
                        format!("{:.6}", q.gap * 1e6),
                        format!("{:.3}", q.force),
                        format!("{:.6}", l.share(q.force)),
                    ]);
                }
            }
        }
        let mut header = vec!["t_s".to_string(), "mesh_force_n".to_string()];
        if let Some((_, info)) = &self.live.run {
            header.extend(info.channels.iter().map(|c| format!("{}_m_s2", c.key())));
        }
        let mut live = Rows::new(&header.iter().map(String::as_str).collect::<Vec<_>>());
        let tr = &self.live.traces;
        for i in 0..tr.t.len() {
            let mut row = vec![format!("{:.9e}", tr.t[i]), format!("{:.3}", tr.force[i])];
            row.extend(
                tr.channels
                    .iter()
                    .map(|q| format!("{:.5}", q.get(i).copied().unwrap_or(f64::NAN))),
            );
            live.row(&row);
        }
        // Every curve of the sweep plot: the compared designs', then the edited design's while
        // it is shown, each run-up ("up") and, with the nonlinear mesh, run-down ("down"); a
        // gap says why, as the plot's hover does.
        let mut sweep = Rows::new(&["design", "branch", "speed_rpm", "dmf_rms_n"]);
        let compared = self
            .compare
            .designs
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.clone(), &self.sweep, i));
        let edited = self
            .edited_sweep_shown()
            .map(|v| ("edited".to_string(), v, 0));
        for (name, view, i) in compared.chain(edited) {
            for (branch, list) in [("up", &view.points), ("down", &view.down)] {
                for (s, v) in list.get(i).into_iter().flatten() {
                    let down = branch == "down";
                    sweep.row(&[
                        name.clone(),
                        branch.to_string(),
                        format!("{s:.0}"),
                        v.map_or_else(
                            || view.branch_gap_reason(i, *s, down),
                            |v| format!("{v:.3}"),
                        ),
                    ]);
                }
            }
        }
        [
            ("mesh stiffness over one mesh cycle", stiffness),
            (
                "loaded contact at the gearbox's torque: STE and pair loads over one mesh cycle",
                loaded,
            ),
            ("live trace of the current run", live),
            ("speed sweep", sweep),
        ]
        .into_iter()
        .map(|(title, rows)| format!("# {title}\n{}", rows.text()))
        .collect::<Vec<_>>()
        .join("\n")
    }
}

impl SweepView {
    /// A sweep of `n` designs with nothing in yet.
    fn empty(n: usize) -> Self {
        Self {
            points: vec![Vec::new(); n],
            unstable: vec![Vec::new(); n],
            separated: vec![Vec::new(); n],
            down: vec![Vec::new(); n],
            jumps: vec![Vec::new(); n],
            failed: vec![Vec::new(); n],
            ..Self::default()
        }
    }

    /// Why design `d` has no value at `speed` (a gap in its curve; the up branch).
    pub fn gap_reason(&self, d: usize, speed: f64) -> String {
        self.branch_gap_reason(d, speed, false)
    }

    /// Why design `d` has no value at `speed` on the down branch (`down`) or the up one.
    pub fn branch_gap_reason(&self, d: usize, speed: f64, down: bool) -> String {
        self.failed
            .get(d)
            .and_then(|l| l.iter().find(|(s, b, _)| *s == speed && *b == down))
            .map_or_else(|| "no steady state".to_string(), |(_, _, why)| why.clone())
    }

    /// One point of the running sweep.
    fn add(&mut self, point: crate::runner::SweepPoint, done: usize, total: usize) {
        self.progress = (done, total);
        if let (Err(e), None) = (&point.result, &self.error) {
            self.error = Some(format!("{} rpm: {e}", point.speed_rpm));
        }
        let d = point.design;
        if d >= self.points.len() {
            return;
        }
        let s = point.result.as_ref().ok();
        let converged = s.filter(|s| s.status == RunStatus::Converged);
        if point.jumped {
            if let Some(j) = self.jumps.get_mut(d) {
                j.push((point.speed_rpm, point.down));
            }
        }
        let shown = point
            .result
            .as_ref()
            .map_err(ToString::to_string)
            .and_then(figures::shown_dmf_rms);
        if let (Err(why), Some(f)) = (&shown, self.failed.get_mut(d)) {
            f.push((point.speed_rpm, point.down, why.clone()));
        }
        if point.down {
            // The down branch: its stable orbits (contact loss is physical there).
            if let Some(pts) = self.down.get_mut(d) {
                pts.push((point.speed_rpm, converged.map(|s| s.dmf.rms)));
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            return;
        }
        if s.is_some_and(|s| s.status == RunStatus::Unstable) {
            self.unstable[d].push(point.speed_rpm);
        }
        // The linear mesh's separated states are not physical; the nonlinear mesh's are. The
        // value shown is the one `figure` and the command line's sweep plot show.
        if converged.is_some_and(figures::linear_apart) {
            self.separated[d].push(point.speed_rpm);
        }
        let v = shown.ok();
        let pts = &mut self.points[d];
        pts.push((point.speed_rpm, v));
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
}

/// The critical speeds the sweep plot marks, of every design of the study (its modes: about
/// 0.1 s a design).
fn critical_marks(study: &Study) -> Vec<(f64, String)> {
    let prepared: Vec<_> = study
        .designs
        .iter()
        .filter_map(|d| crate::study::prepare(study, d).ok())
        .collect();
    crate::study::designs::critical_speed_marks(&prepared)
}

/// The file name of an export: the design and the local time, readable.
pub fn export_name(design: &str, extension: &str) -> String {
    format!("hcr-explorer-{}-{}.{extension}", file_stem(design), stamp())
}

/// A design's name as a file name part (letters and digits; anything else an underscore).
fn file_stem(design: &str) -> String {
    design
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// The local time as a file name part that reads and sorts: 2026-12-15_14-03-22.
pub fn stamp() -> String {
    chrono::Local::now().format("%Y-%m-%d_%H-%M-%S").to_string()
}

/// A Harris map on its way from its thread ([`spawn_harris`]). Dropping it (a newer reload)
/// tells the thread to stop after the curve it is on.
#[derive(Debug)]
pub struct PendingHarris {
    rx: crossbeam_channel::Receiver<Option<HarrisMap>>,
    wanted: Arc<std::sync::atomic::AtomicBool>,
}

impl Drop for PendingHarris {
    fn drop(&mut self) {
        self.wanted
            .store(false, std::sync::atomic::Ordering::Relaxed);
    }
}

/// The Harris map of `pair` for the relief `family` over `torques`, computed on a thread at
/// the background sweeps' priority, then `wake`; the receiver gets it (None where it cannot
/// be computed). A map no longer wanted stops between two curves and sends nothing.
fn spawn_harris(
    pair: GearPair,
    tvms: Tvms,
    family: Vec<Relief>,
    torques: Vec<f64>,
    wake: Arc<dyn Fn() + Send + Sync>,
) -> PendingHarris {
    let (tx, rx) = crossbeam_channel::bounded(1);
    let wanted = Arc::new(std::sync::atomic::AtomicBool::new(true));
    let go_on = wanted.clone();
    // A thread that cannot start drops its sender: the receiver reads disconnected, and
    // `take_harris` ends the wait with no map.
    let _ = std::thread::Builder::new()
        .name("hcr-harris".into())
        .spawn(move || {
            crate::runner::lower_priority_of_this_thread();
            let map = harris_map_while(&pair, &tvms, &family, &torques, || {
                go_on.load(std::sync::atomic::Ordering::Relaxed)
            });
            // Stopped: a newer reload has dropped the receiver, nothing to tell.
            if !matches!(map, Ok(None)) {
                let _ = tx.send(map.ok().flatten());
                wake();
            }
        });
    PendingHarris { rx, wanted }
}

/// A waker in a struct that prints (the editor is `Debug`).
#[derive(Clone)]
struct Wake(Arc<dyn Fn() + Send + Sync>);

impl std::fmt::Debug for Wake {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Wake")
    }
}
