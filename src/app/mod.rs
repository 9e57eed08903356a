//! The explorer: application state, the egui panels and the frame (3D view + panels), shared
//! by the window ([`window`]) and the headless screenshot ([`headless`]).
//!
//! Panels return intents ([`Intent`]); [`App::apply`] turns them into runner commands. Panels
//! never touch channels.

pub mod gfx;
pub mod headless;
pub mod panels;
pub mod window;

use std::collections::VecDeque;
use std::path::PathBuf;

use crate::io::config::{PairConfig, Study};
use crate::runner::{
    Command, Event, Frame, RunConfig, RunId, RunInfo, RunnerHandle, SweepLane, SweepRequest,
};
use crate::sim::gearbox::{speed_grid, SteadyState};
use crate::sim::geometry::GearPair;
use crate::sim::tvms::Tvms;

/// What a panel asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Intent {
    /// The design or the speed changed: restart the run.
    Reconfigure,
    /// Run or pause.
    SetRunning(bool),
    /// Slow motion factor.
    SetTimeScale(f64),
    /// Start the speed sweep of both paper designs.
    StartSweep,
    /// Cancel it.
    CancelSweep,
    /// Write a PNG of the window.
    ExportPng,
    /// Write the plotted data as CSV.
    ExportCsv,
    /// Reset the orbit camera.
    ResetCamera,
    /// Restart the simulation thread after a panic.
    RestartRunner,
}

/// Which design the sliders edit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignChoice {
    /// The paper's standard pair.
    Standard,
    /// The paper's HCR pair.
    Hcr,
    /// A user's variation.
    Custom,
}

/// Live traces of the current run (bounded ring buffers).
#[derive(Debug, Clone, Default)]
pub struct Traces {
    /// Time, s.
    pub t: VecDeque<f64>,
    /// Mesh force, N.
    pub force: VecDeque<f64>,
    /// Housing accelerations, `[point * 2 + axis]`.
    pub accel: [VecDeque<f64>; 8],
}

/// Samples kept in the live traces.
pub const TRACE_LEN: usize = 1200;

/// The sweep shown in the sweep panel.
#[derive(Debug, Clone, Default)]
pub struct SweepView {
    /// Sweep number of the runner.
    pub id: u64,
    /// Running.
    pub running: bool,
    /// Points done and total.
    pub progress: (usize, usize),
    /// (speed, DMF RMS) per design (Standard, HCR); None where not converged.
    pub points: [Vec<(f64, Option<f64>)>; 2],
    /// Predicted critical speeds (speed, label).
    pub critical: Vec<(f64, String)>,
    /// Speeds where the design is parametrically unstable (Floquet multiplier > 1), per design.
    pub unstable: [Vec<f64>; 2],
    /// The first error of a failed point, shown in the panel.
    pub error: Option<String>,
    /// Speeds where the linear steady state separates the teeth (F_m < 0: not physical), per
    /// design; left out of the curve.
    pub separated: [Vec<f64>; 2],
}

/// The whole state of the explorer.
pub struct App {
    /// The study (gearbox, settings, the paper's pairs).
    pub study: Study,
    /// Which design.
    pub choice: DesignChoice,
    /// The design being edited (file units).
    pub params: PairConfig,
    /// Pinion speed, rpm.
    pub speed_rpm: f64,
    /// Displacement amplification of the 3D view.
    pub amplification: f64,
    /// Slow motion (simulated s per wall s).
    pub time_scale: f64,
    /// Running or paused.
    pub running: bool,
    /// Validated geometry of the edited design, or the message why not.
    pub geometry: Result<GearPair, String>,
    /// The last valid geometry (what runs).
    pub last_valid: Option<GearPair>,
    /// The pair of the run that [`Self::frame`] belongs to: the one the 3D view draws.
    pub frame_pair: Option<std::sync::Arc<GearPair>>,
    /// TVMS of Standard, HCR and the edited design.
    pub tvms: [Option<Tvms>; 3],
    /// The runner.
    pub runner: Option<RunnerHandle>,
    /// Current run id and what it is.
    pub run: Option<(RunId, RunInfo)>,
    /// Live traces.
    pub traces: Traces,
    /// Steady states at the current speed of Standard and HCR (from a two-point sweep).
    pub stats: [Option<SteadyState>; 2],
    /// Steady state of the edited design's run.
    pub own_stats: Option<SteadyState>,
    /// The steady-state time history of the current run (one mesh period).
    pub own_history: Option<Box<crate::sim::gearbox::History>>,
    /// The last scene frame.
    pub frame: Option<Frame>,
    /// The last error (shown in the UI; the previous good state stays).
    pub error: Option<String>,
    /// The speed sweep.
    pub sweep: SweepView,
    /// The two-point sweep that fills [`App::stats`].
    pub stats_sweep_id: Option<u64>,
    /// Sweep ids handed out so far (the runner numbers them in order).
    pub sweeps_started: u64,
    /// Housing point (0…3) and axis (0 x, 1 y) of the acceleration plot.
    pub accel_choice: (usize, usize),
    /// Where exports go.
    pub export_dir: PathBuf,
    /// The folder being browsed in the export-folder picker, while it is open.
    pub folder_picker: Option<PathBuf>,
    /// Status line (last export, etc.).
    pub status: String,
    /// The orbit camera.
    pub camera: Option<crate::render::OrbitCamera>,
    /// Bearing positions of each shaft, m (for the scene).
    pub bearing_positions: [Vec<f64>; 2],
    /// A configuration change waits to be sent (debounced by the frame loop).
    pub dirty: bool,
}

impl std::fmt::Debug for App {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("App")
            .field("choice", &self.choice)
            .finish_non_exhaustive()
    }
}

fn waker_none() -> Box<dyn Fn() + Send + Sync> {
    Box::new(|| {})
}

impl App {
    /// The explorer on `study`, showing its pair `design` (default: the HCR pair, else the
    /// first), with a runner whose waker is `waker`.
    pub fn new(
        study: Study,
        design: Option<&str>,
        speed_rpm: f64,
        waker: Option<Box<dyn Fn() + Send + Sync>>,
    ) -> anyhow::Result<Self> {
        let pick = design.unwrap_or("HCR");
        let named = study
            .pair(pick)
            .or_else(|| study.pairs.first())
            .ok_or_else(|| anyhow::anyhow!("the study has no pairs"))?;
        let choice = if named.name.eq_ignore_ascii_case("standard") {
            DesignChoice::Standard
        } else if named.name.eq_ignore_ascii_case("hcr") {
            DesignChoice::Hcr
        } else {
            DesignChoice::Custom
        };
        let params = named.config.clone();
        let runner = RunnerHandle::spawn(waker.unwrap_or_else(waker_none))?;
        let bearing_positions = [0, 1].map(|s| {
            study.gearbox.shafts[s]
                .bearings
                .iter()
                .map(|b| b.position)
                .collect()
        });
        let mut app = Self {
            choice,
            params,
            speed_rpm,
            amplification: 300.0,
            time_scale: 2e-4,
            running: true,
            geometry: Err(String::new()),
            last_valid: None,
            frame_pair: None,
            tvms: [None, None, None],
            runner: Some(runner),
            run: None,
            traces: Traces::default(),
            stats: [None, None],
            own_stats: None,
            own_history: None,
            frame: None,
            error: None,
            sweep: SweepView::default(),
            stats_sweep_id: None,
            sweeps_started: 0,
            accel_choice: (0, 0),
            export_dir: PathBuf::from("."),
            folder_picker: None,
            status: String::new(),
            camera: None,
            bearing_positions,
            dirty: false,
            study,
        };
        // Predicted critical speeds of the paper's designs for the sweep plot (modes: ~0.1 s).
        let names: Vec<String> = ["Standard", "HCR"]
            .iter()
            .filter(|n| app.study.pair(n).is_some())
            .map(|n| n.to_string())
            .collect();
        if let Ok(designs) = crate::io::cli::prepare_designs(&app.study, &names) {
            for d in &designs {
                for c in crate::io::dynamics_report::critical_speeds(d) {
                    if c.mesh_strain >= 0.2 {
                        app.sweep.critical.push((
                            c.speed_rpm,
                            format!("{} h{} × {:.0} Hz", d.name, c.harmonic, c.frequency_hz),
                        ));
                    }
                }
            }
        }
        let options = app.study.mesh_stiffness.options();
        for (i, name) in ["Standard", "HCR"].iter().enumerate() {
            if let Some(p) = app.study.pair(name) {
                app.tvms[i] = Tvms::compute(
                    &p.pair,
                    &options,
                    app.study.mesh_stiffness.samples_per_cycle,
                )
                .ok();
            }
        }
        app.revalidate();
        if let Some(r) = &app.runner {
            r.send(Command::SetTimeScale(app.time_scale));
        }
        app.apply(Intent::Reconfigure);
        Ok(app)
    }

    /// Name of the design shown.
    pub fn design_name(&self) -> String {
        match self.choice {
            DesignChoice::Standard => "Standard".into(),
            DesignChoice::Hcr => "HCR".into(),
            DesignChoice::Custom => format!("Custom ({})", self.params.name),
        }
    }

    /// Validates the edited design and recomputes its TVMS (cheap: under a millisecond).
    pub fn revalidate(&mut self) {
        self.geometry = self
            .params
            .to_gear_pair(std::path::Path::new("explorer"))
            .map_err(|e| e.to_string().replace("explorer: ", ""));
        if let Ok(pair) = &self.geometry {
            let options = self.study.mesh_stiffness.options();
            match Tvms::compute(pair, &options, self.study.mesh_stiffness.samples_per_cycle) {
                Ok(t) => {
                    self.tvms[2] = Some(t);
                    self.last_valid = Some(pair.clone());
                }
                Err(e) => self.geometry = Err(e.to_string()),
            }
        }
    }

    /// Loads the paper's pair `name` into the editor.
    pub fn select(&mut self, choice: DesignChoice) {
        self.choice = choice;
        let name = match choice {
            DesignChoice::Standard => "Standard",
            DesignChoice::Hcr => "HCR",
            DesignChoice::Custom => return,
        };
        if let Some(p) = self.study.pair(name) {
            self.params = p.config.clone();
        }
        self.revalidate();
    }

    fn run_config(&self, name: &str, pair: &GearPair, speed_rpm: f64) -> RunConfig {
        RunConfig {
            name: name.to_string(),
            pair: pair.clone(),
            gearbox: self.study.gearbox.clone(),
            stiffness: self.study.mesh_stiffness.options(),
            samples_per_cycle: self.study.mesh_stiffness.samples_per_cycle,
            settings: self.study.run_settings,
            speed_rpm,
        }
    }

    fn paper_configs(&self, speed: f64) -> Vec<RunConfig> {
        ["Standard", "HCR"]
            .iter()
            .filter_map(|n| {
                self.study
                    .pair(n)
                    .map(|p| self.run_config(n, &p.pair, speed))
            })
            .collect()
    }

    /// Turns an intent into commands.
    pub fn apply(&mut self, intent: Intent) {
        let Some(runner) = &self.runner else {
            if intent == Intent::RestartRunner {
                self.restart_runner();
            }
            return;
        };
        match intent {
            Intent::Reconfigure => {
                if let Some(pair) = self.last_valid.clone() {
                    if self.geometry.is_ok() {
                        runner.configure(self.run_config(
                            &self.design_name(),
                            &pair,
                            self.speed_rpm,
                        ));
                        self.own_stats = None;
                        self.own_history = None;
                        self.stats = [None, None];
                        // The RMS/P-P table compares Standard and HCR at this speed.
                        runner.send(Command::StartSweep(SweepRequest {
                            designs: self.paper_configs(self.speed_rpm),
                            speeds: vec![self.speed_rpm],
                            lane: SweepLane::Table,
                        }));
                        self.sweeps_started += 1;
                        self.stats_sweep_id = Some(self.sweeps_started);
                    }
                }
            }
            Intent::SetRunning(r) => {
                self.running = r;
                runner.send(Command::SetRunning(r));
            }
            Intent::SetTimeScale(s) => {
                self.time_scale = s;
                runner.send(Command::SetTimeScale(s));
            }
            Intent::StartSweep => {
                let s = &self.study.sweep;
                // The periodic solver makes the study's full grid quick (about a second).
                let speeds = speed_grid(s.speed_min_rpm, s.speed_max_rpm, s.speed_step_rpm);
                runner.send(Command::StartSweep(SweepRequest {
                    designs: self.paper_configs(s.speed_min_rpm).into_iter().collect(),
                    speeds,
                    lane: SweepLane::Speed,
                }));
                self.sweeps_started += 1;
                self.sweep = SweepView {
                    id: self.sweeps_started,
                    running: true,
                    critical: self.sweep.critical.clone(),
                    ..SweepView::default()
                };
            }
            Intent::CancelSweep => runner.send(Command::CancelSweep),
            Intent::RestartRunner => self.restart_runner(),
            Intent::ExportPng | Intent::ExportCsv | Intent::ResetCamera => {}
        }
    }

    fn restart_runner(&mut self) {
        self.runner = None;
        match RunnerHandle::spawn(waker_none()) {
            Ok(r) => {
                self.runner = Some(r);
                self.error = None;
                self.apply(Intent::Reconfigure);
            }
            Err(e) => self.error = Some(format!("cannot start the simulation thread: {e}")),
        }
    }

    /// Takes what the runner sent: events (stale ones dropped by run id) and the newest frame.
    pub fn pump(&mut self) {
        let Some(runner) = &self.runner else { return };
        let current = runner.current_run();
        let events = runner.drain_events();
        let frame = runner.take_frame();
        for e in events {
            match e {
                Event::Started { run_id, info } if run_id == current => {
                    self.run = Some((run_id, info));
                    self.traces = Traces::default();
                    self.error = None;
                }
                Event::Samples { run_id, batch } if run_id == current => {
                    let tr = &mut self.traces;
                    tr.t.extend(batch.t.iter());
                    tr.force.extend(batch.force.iter());
                    for (q, b) in tr.accel.iter_mut().zip(batch.accel.iter()) {
                        q.extend(b.iter());
                    }
                    while tr.t.len() > TRACE_LEN {
                        tr.t.pop_front();
                        tr.force.pop_front();
                        for q in tr.accel.iter_mut() {
                            q.pop_front();
                        }
                    }
                }
                Event::Stats {
                    run_id,
                    steady,
                    history,
                } if run_id == current => {
                    self.own_stats = Some(steady);
                    self.own_history = history;
                }
                Event::Failed { run_id, error } if run_id == current => self.error = Some(error),
                Event::SweepPoint {
                    sweep_id,
                    point,
                    done,
                    total,
                } => {
                    if Some(sweep_id) == self.stats_sweep_id {
                        if let Ok(s) = point.result {
                            if point.design < 2 {
                                self.stats[point.design] = Some(s);
                            }
                        }
                    } else if sweep_id == self.sweep.id {
                        self.sweep.progress = (done, total);
                        if let (Err(e), None) = (&point.result, &self.sweep.error) {
                            self.sweep.error = Some(format!("{} rpm: {e}", point.speed_rpm));
                        }
                        if point.design < 2 {
                            let unstable = point.result.as_ref().is_ok_and(|s| {
                                s.status == crate::sim::gearbox::RunStatus::Unstable
                            });
                            if unstable {
                                self.sweep.unstable[point.design].push(point.speed_rpm);
                            }
                            let converged =
                                point.result.as_ref().ok().filter(|s| {
                                    s.status == crate::sim::gearbox::RunStatus::Converged
                                });
                            if converged.is_some_and(|s| s.separated_steps > 0) {
                                self.sweep.separated[point.design].push(point.speed_rpm);
                            }
                            let v = converged
                                .filter(|s| s.separated_steps == 0)
                                .map(|s| s.dmf.rms);
                            let pts = &mut self.sweep.points[point.design];
                            pts.push((point.speed_rpm, v));
                            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                        }
                    }
                }
                Event::SweepFinished { sweep_id, .. } if sweep_id == self.sweep.id => {
                    self.sweep.running = false
                }
                Event::Panicked { message } => {
                    self.error = Some(format!(
                        "the simulation thread stopped: {message}. Press \"Restart simulation\"."
                    ));
                }
                _ => {}
            }
        }
        // A frame is drawn with the pair of its own run (known once its Started event is in).
        if let (Some(f), Some((id, info))) = (frame, &self.run) {
            if f.run_id == current && f.run_id == *id {
                self.frame_pair = Some(info.pair.clone());
                self.frame = Some(f);
            }
        }
        if self.runner.as_ref().is_some_and(|r| !r.is_alive()) && self.error.is_none() {
            self.error =
                Some("the simulation thread stopped. Press \"Restart simulation\".".into());
        }
    }

    /// The plotted data (TVMS curves, live traces, sweep) as CSV with units in the headers.
    pub fn plotted_csv(&self) -> String {
        let mut out = String::from("# TVMS over one mesh cycle\ndesign,pinion_angle_deg,k_total_n_per_mm,pairs_in_contact\n");
        for (name, t) in ["Standard", "HCR", "edited"].iter().zip(&self.tvms) {
            if let Some(t) = t {
                for r in &t.regions {
                    for i in 0..r.len() {
                        out += &format!(
                            "{name},{:.5},{:.1},{}\n",
                            crate::units::rad_to_deg(r.sigma(i) / t.pinion_base_radius),
                            r.total[i] * 1e-3,
                            r.pairs
                        );
                    }
                }
            }
        }
        out += "\n# live trace of the current run\nt_s,mesh_force_n,m1_x_m_s2,m1_y_m_s2,m2_x_m_s2,m2_y_m_s2,m3_x_m_s2,m3_y_m_s2,m4_x_m_s2,m4_y_m_s2\n";
        for i in 0..self.traces.t.len() {
            out += &format!("{:.9e},{:.3}", self.traces.t[i], self.traces.force[i]);
            for q in &self.traces.accel {
                out += &format!(",{:.5}", q.get(i).copied().unwrap_or(f64::NAN));
            }
            out += "\n";
        }
        out += "\n# speed sweep\ndesign,speed_rpm,dmf_rms_n\n";
        for (name, pts) in ["Standard", "HCR"].iter().zip(&self.sweep.points) {
            for (s, v) in pts {
                out += &format!(
                    "{name},{s:.0},{}\n",
                    v.map_or(String::from("not converged"), |v| format!("{v:.3}"))
                );
            }
        }
        out
    }
}
