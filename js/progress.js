// The overall progress `fraction` of a run (0 to 1, never decreasing), derived from what each
// progress event of the binding carries (phase, vertices, queues, optimization stage): the
// binding reports no vertex estimate, so the estimate within a refinement phase is the
// vertices inserted in it against those plus the queue of elements still to refine (each
// refined element inserts at most one vertex). Each phase owns a share of [0, 1] (the
// optimization stages about half: with the default perturb and exude they take about as long
// as the refinement, on the sphere and on fandisk); the optimization's share is split evenly
// among its stages, and within a stage, which reports no progress of its own, the fraction
// creeps towards the stage's end as its time passes (against its `timeLimit` when it has one,
// else against the refinement's time), never reaching it.

/** The stages that run by default (CGAL's `make_mesh_3`): perturb and exude. */
const DEFAULT_STAGES = { lloyd: false, odt: false, perturb: true, exude: true };

/**
 * How many optimization stages the options ask for (0 with `surfaceOnly`).
 *
 * @param {object} options the API's options
 */
export function plannedStages(options) {
  if (!options || options.surfaceOnly) return 0;
  const o = options.optimize && typeof options.optimize === 'object' ? options.optimize : {};
  let n = 0;
  for (const [stage, on] of Object.entries(DEFAULT_STAGES)) {
    const v = o[stage] === undefined ? on : o[stage];
    if (v !== false && v !== null) n++;
  }
  return n;
}

/**
 * The shares of [0, 1] of each phase: `[start, end]`.
 *
 * @param {boolean} surfaceOnly
 * @param {number} stages planned optimization stages
 */
function phaseRanges(surfaceOnly, stages) {
  if (surfaceOnly) return { init: [0, 0.03], surface: [0.03, 1], cellScan: [1, 1], volume: [1, 1], optimize: [1, 1] };
  if (stages === 0) return { init: [0, 0.03], surface: [0.03, 0.4], cellScan: [0.4, 0.45], volume: [0.45, 1], optimize: [1, 1] };
  return { init: [0, 0.02], surface: [0.02, 0.2], cellScan: [0.2, 0.22], volume: [0.22, 0.5], optimize: [0.5, 1] };
}

/** A stage's own time limit (seconds) in the options, or 0. */
function stageTimeLimit(options, stage) {
  const o = options && options.optimize && typeof options.optimize === 'object' ? options.optimize[stage] : undefined;
  return o && typeof o === 'object' && o.timeLimit > 0 ? o.timeLimit : 0;
}

/**
 * A tracker for one run: `next(p)` returns the fraction after progress event `p`.
 *
 * @param {object} options the API's options (`surfaceOnly`, `optimize`)
 */
export function progressTracker(options) {
  const surfaceOnly = Boolean(options && options.surfaceOnly);
  const ranges = phaseRanges(surfaceOnly, plannedStages(options));
  let fraction = 0;
  let phase = null;
  let phaseStartVertices = 0;
  // Seconds when the refinement ended and when the current stage started.
  let refineS = 0;
  let stage = null;
  let stageStartS = 0;
  return {
    next(p) {
      if (p.done) {
        fraction = 1;
        return fraction;
      }
      if (p.phase !== phase) {
        phase = p.phase;
        phaseStartVertices = p.vertices;
        if (phase === 'optimize') refineS = p.elapsedS;
      }
      if (p.phase === 'optimize' && `${p.stage}:${p.stageIndex}` !== stage) {
        stage = `${p.stage}:${p.stageIndex}`;
        stageStartS = p.elapsedS;
      }
      const [a, b] = ranges[p.phase] || [fraction, fraction];
      let within = 0;
      if (p.phase === 'surface') {
        const added = p.vertices - phaseStartVertices;
        within = added / Math.max(1, added + p.queueFacets);
      } else if (p.phase === 'volume') {
        const added = p.vertices - phaseStartVertices;
        within = added / Math.max(1, added + p.queueCells);
      } else if (p.phase === 'optimize' && p.stages > 0) {
        const limit = stageTimeLimit(options, p.stage);
        const t = Math.max(0, p.elapsedS - stageStartS);
        const inStage = limit > 0 ? Math.min(0.95, t / limit) : 0.95 * (1 - Math.exp(-t / Math.max(0.1, refineS)));
        within = (p.stageIndex + inStage) / p.stages;
      }
      // Never 1 before the end: only the last event (done) says the run is over.
      const f = Math.min(0.999, a + (b - a) * Math.min(1, Math.max(0, within)));
      fraction = Math.max(fraction, f);
      return fraction;
    },
  };
}
