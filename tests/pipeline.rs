//! The library pipeline (issue 20): refinement then the optimization stages as steps of one
//! type, with one budget (vertices, time, memory, abort) and one observer.

#[path = "common/support.rs"]
mod support;

use delmesh::domain::implicit::implicit_domain;
use delmesh::domain::labeled::Bounds;
use delmesh::domain::Domain;
use delmesh::geometry::DVec3;
use delmesh::mesh::Mesh;
use delmesh::optimize::{OptimizeOptions, Optimizer};
use delmesh::pipeline::{Observer, Pipeline, Progress, StageKind, Stop};
use delmesh::refine::{MeshError, MeshOptions, Mesher};
use delmesh::warning::{Warning, WarningKind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

fn sphere() -> Box<dyn Domain> {
    let b = Bounds::Sphere { center: DVec3::ZERO, radius: 1.5 };
    Box::new(implicit_domain(|p: DVec3| p.length() - 1.0, b, 1e-4, "sphere").unwrap())
}

fn criteria(size: f64) -> delmesh::criteria::Criteria {
    support::criteria(30.0, size, size / 5.0, 2.0, size)
}

/// The same mesh as refinement and optimization run by hand (what the CLI and the wasm
/// binding did before the pipeline).
#[test]
fn the_pipeline_runs_refinement_then_the_stages() {
    let opt = OptimizeOptions::default();
    let mut p = Pipeline::new(sphere(), criteria(0.2), MeshOptions::default(), opt.clone()).unwrap();
    let end = p.run().unwrap();
    assert!(end.done && end.stage == StageKind::Done && p.complete() && p.stopped().is_none());
    let stats = p.stage_stats().to_vec();
    assert_eq!(stats.iter().map(|s| s.stage.name()).collect::<Vec<_>>(), ["perturb", "exude"]);
    assert!(p.optimize_seconds() > 0.0 && p.histogram_before().is_some());
    let mesh = p.take_mesh();
    assert!(mesh.num_tetrahedra() > 100);
    assert_eq!(p.take_mesh().num_vertices(), 0, "taken once");

    let mut m = Mesher::new(sphere(), criteria(0.2), MeshOptions::default()).unwrap();
    m.run().unwrap();
    let c = m.criteria().clone();
    let (cx, domain) = m.into_parts();
    let mut cx = cx.unwrap();
    Optimizer::new(&opt, Some(&c)).unwrap().run(&mut cx, domain.as_ref()).unwrap();
    let by_hand = Mesh::from_complex(&cx);
    assert_eq!(mesh.positions, by_hand.positions);
    assert_eq!(mesh.tetrahedra, by_hand.tetrahedra);
    assert_eq!(mesh.triangles, by_hand.triangles);
}

#[derive(Default)]
struct Seen {
    warnings: Vec<Warning>,
    stages: Vec<StageKind>,
    last: Option<Progress>,
}

struct Recorder(Arc<Mutex<Seen>>);

impl Observer for Recorder {
    fn progress(&mut self, p: &Progress) {
        let mut s = self.0.lock().unwrap();
        if s.stages.last() != Some(&p.stage) {
            s.stages.push(p.stage);
        }
        s.last = Some(*p);
    }

    fn warning(&mut self, w: &Warning) {
        self.0.lock().unwrap().warnings.push(w.clone());
    }
}

/// The observer sees every warning once, in the pipeline's order, and the stages in order.
#[test]
fn the_observer_sees_warnings_and_stages_in_order() {
    // No size criterion: default sizes, a warning of its kind.
    let c = delmesh::criteria::Criteria { facet_angle: Some(25.0), ..Default::default() };
    let mut p = Pipeline::new(sphere(), c, MeshOptions::default(), OptimizeOptions::default()).unwrap();
    let seen = Arc::new(Mutex::new(Seen::default()));
    p.set_observer(Box::new(Recorder(seen.clone())));
    let end = p.run().unwrap();
    let s = seen.lock().unwrap();
    assert_eq!(s.warnings, p.warnings());
    assert!(s.warnings.iter().any(|w| w.kind == WarningKind::DefaultSizes), "{:?}", s.warnings);
    assert_eq!(s.stages, [StageKind::Refine, StageKind::Optimize, StageKind::Done]);
    assert_eq!(s.last, Some(end));
}

/// An abort stops the run at the next step with the mesh as it is.
#[test]
fn an_abort_stops_at_the_next_step_with_the_partial_mesh() {
    let mut p = Pipeline::new(sphere(), criteria(0.05), MeshOptions::default(), OptimizeOptions::default()).unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    p.set_abort(flag.clone());
    for _ in 0..3 {
        assert!(!p.step(64).unwrap().done);
    }
    flag.store(true, Ordering::Relaxed);
    let end = p.step(64).unwrap();
    assert!(end.done && !p.complete());
    assert_eq!(p.stopped(), Some(&Stop::Aborted));
    assert!(p.stage_stats().is_empty(), "no optimization after an abort");
    assert!(p.take_mesh().num_vertices() > 0);
}

/// The vertex budget stops refinement with a partial mesh, and no stage runs after it.
#[test]
fn a_budget_stop_keeps_the_partial_mesh() {
    let o = MeshOptions { max_vertices: Some(2000), ..Default::default() };
    let mut p = Pipeline::new(sphere(), criteria(0.05), o, OptimizeOptions::default()).unwrap();
    assert_eq!(p.budget().max_vertices, Some(2000));
    let end = p.run().unwrap();
    assert!(end.done && !p.complete());
    assert_eq!(end.refine.vertices, 2000);
    assert!(matches!(p.stopped(), Some(Stop::Budget(MeshError::MaxVertices { limit: 2000 }))), "{:?}", p.stopped());
    assert!(p.stage_stats().is_empty());
    let n = p.take_mesh().num_vertices();
    assert!(n > 0 && n <= 2000, "{n}");
}

/// The time limit covers refinement and optimization: once refinement is over, what is left
/// is the limit less refinement's seconds (the optimizer's deadline).
#[test]
fn the_stages_get_what_refinement_left_of_the_time_limit() {
    let o = MeshOptions { time_limit: Some(1e6), ..Default::default() };
    let mut p = Pipeline::new(sphere(), criteria(0.1), o, OptimizeOptions::default()).unwrap();
    assert_eq!(p.time_left(), Some(1e6));
    while p.progress().stage == StageKind::Refine {
        p.step(256).unwrap();
    }
    let refine_s = p.progress().refine.elapsed_s;
    assert!(refine_s > 0.0);
    let left = p.time_left().unwrap();
    assert!(left <= 1e6 - refine_s && left > 1e6 - refine_s - 60.0, "{refine_s} {left}");
    assert_eq!(p.run().unwrap().stage, StageKind::Done);
    assert!(p.complete() && !p.has_warning(WarningKind::OptimizationTimeLimit));
}

/// Invalid optimization options are refused when the pipeline is made, with their code.
#[test]
fn invalid_stage_options_are_refused_up_front() {
    let bad = delmesh::optimize::StageOptions { sliver_bound: 95.0, ..Default::default() };
    let opt = OptimizeOptions { perturb: Some(bad), ..Default::default() };
    let e = Pipeline::new(sphere(), criteria(0.2), MeshOptions::default(), opt.clone()).err().expect("refused");
    assert_eq!(e.code(), delmesh::error::ErrorCode::InvalidOption);
    assert!(matches!(
        e,
        delmesh::pipeline::PipelineError::Optimize(delmesh::optimize::OptimizeError::Options(o)) if o.stage() == delmesh::optimize::Stage::Perturb
    ));
    // A surface-only run has no stages: nothing to refuse.
    let o = MeshOptions { surface_only: true, ..Default::default() };
    assert!(Pipeline::new(sphere(), criteria(0.2), o, opt).is_ok());
}

/// A label function slower than the time limit is stopped inside initialization through the
/// one deadline, and the run ends as a time-limit stop.
#[test]
fn the_deadline_stops_a_slow_label_function_in_initialization() {
    let b = Bounds::Sphere { center: DVec3::ZERO, radius: 1.5 };
    let slow = implicit_domain(
        |p: DVec3| {
            std::thread::sleep(std::time::Duration::from_micros(200));
            p.length() - 1.0
        },
        b,
        1e-4,
        "slow sphere",
    )
    .unwrap();
    let o = MeshOptions { time_limit: Some(0.2), ..Default::default() };
    let mut p = Pipeline::new(Box::new(slow), criteria(0.1), o, OptimizeOptions::default()).unwrap();
    let t0 = std::time::Instant::now();
    let end = p.run().unwrap();
    assert!(end.done);
    assert!(matches!(p.stopped(), Some(Stop::Budget(MeshError::TimeLimit { .. }))), "{:?}", p.stopped());
    assert_eq!(end.refine.phase, delmesh::refine::Phase::Init);
    // The clock is read every 64 evaluations of 0.2 ms: far less than a full probe.
    assert!(t0.elapsed().as_secs_f64() < 5.0);
    assert_eq!(delmesh::domain::Deadline::current(), delmesh::domain::Deadline::NONE, "removed after the step");
}
