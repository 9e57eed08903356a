//! The explorer's design map as a background job: the static metrics of a fine grid at once
//! (all cores, at a lower priority than drawing), then the dynamics of a coarse grid cell by
//! cell on one thread that runs only on an idle core, each reported as it lands. Dropping the job, or starting another, cancels it between
//! cells.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crossbeam_channel::{unbounded, Receiver};

use crate::study::map::{CellResult, Map, MapSpec};
use crate::study::Study;

/// Runs the calling thread only when a core would otherwise be idle (Linux `SCHED_IDLE`; where
/// that is refused, nice 19). Elsewhere a no-op.
fn idle_priority_of_this_thread() {
    #[cfg(target_os = "linux")]
    // SAFETY: sched_setscheduler and setpriority take plain integers and a parameter struct
    // that lives on this stack for the call; a failure leaves the priority as it was.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) != 0 {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            let _ = libc::setpriority(libc::PRIO_PROCESS, tid, 19);
        }
    }
}

/// What a map job reports.
#[derive(Debug, Clone)]
pub enum MapUpdate {
    /// Every cell of the static grid, in cell order, and the seconds it took.
    Static(Vec<CellResult>, f64),
    /// One cell of the dynamic grid.
    Dynamic(CellResult),
    /// The dynamic grid is complete, this many seconds after the job started.
    Done(f64),
    /// The map could not start (the base design is not in the study, a bad spec).
    Failed(String),
}

/// A running design map.
#[derive(Debug)]
pub struct MapJob {
    rx: Receiver<MapUpdate>,
    cancel: Arc<AtomicBool>,
}

impl MapJob {
    /// Starts the map of `study`'s design `fine.base`: the static metrics over `fine`, then,
    /// with `coarse`, the dynamics over its cells. `waker` is called after each update.
    pub fn start(
        study: Study,
        fine: MapSpec,
        coarse: Option<MapSpec>,
        waker: Arc<dyn Fn() + Send + Sync>,
    ) -> std::io::Result<Self> {
        let (tx, rx) = unbounded();
        let cancel = Arc::new(AtomicBool::new(false));
        let stop = cancel.clone();
        std::thread::Builder::new()
            .name("hcr-map".into())
            .spawn(move || {
                super::thread::lower_priority_of_this_thread();
                let send = |u: MapUpdate| {
                    let _ = tx.send(u);
                    waker();
                };
                let started = std::time::Instant::now();
                let map = match Map::new(&study, fine) {
                    Ok(m) => m,
                    Err(e) => return send(MapUpdate::Failed(e.to_string())),
                };
                let cells: Vec<usize> = (0..map.spec().cells()).collect();
                // A newer map (a slider released again) stops this one between cells.
                let stopped = || stop.load(Ordering::Relaxed);
                let run = || map.run_until(&cells, &|_| {}, &stopped);
                let all = match super::thread::background_pool() {
                    Some(pool) => pool.install(run),
                    None => run(),
                };
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                send(MapUpdate::Static(all, started.elapsed().as_secs_f64()));
                let Some(coarse) = coarse else {
                    return send(MapUpdate::Done(started.elapsed().as_secs_f64()));
                };
                let map = match Map::new(&study, coarse) {
                    Ok(m) => m,
                    Err(e) => return send(MapUpdate::Failed(e.to_string())),
                };
                // One thread that runs only when a core is idle: the window's drawing (which on
                // a software rasteriser needs both cores) is never slowed by it.
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .thread_name(|_| "hcr-map-dynamics".into())
                    .start_handler(|_| idle_priority_of_this_thread())
                    .build();
                for i in 0..map.spec().cells() {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let cell = || map.cell(i);
                    let r = match &pool {
                        Ok(pool) => pool.install(cell),
                        Err(_) => cell(),
                    };
                    send(MapUpdate::Dynamic(r));
                }
                send(MapUpdate::Done(started.elapsed().as_secs_f64()));
            })?;
        Ok(Self { rx, cancel })
    }

    /// What arrived since the last call.
    pub fn drain(&self) -> Vec<MapUpdate> {
        self.rx.try_iter().collect()
    }
}

impl Drop for MapJob {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}
