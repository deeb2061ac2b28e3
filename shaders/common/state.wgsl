// The state words: the step's clock, counts, flags and budgets, one u32 each (atomics),
// with their twins in src/params.rs (state).

// state words
const S_N_TOTAL: u32 = 0u;
const S_N_LIVE: u32 = 1u;
const S_N_NEW: u32 = 2u;
const S_OVERFLOW: u32 = 3u;
const S_UMAX: u32 = 4u;
const S_YMIN: u32 = 5u;
const S_YMAX: u32 = 6u;
const S_DEL_LO: u32 = 7u;
const S_DEL_HI: u32 = 8u;
const S_DEL_COUNT: u32 = 9u;
const S_UNSTABLE: u32 = 10u;
const S_UNSTABLE_ID: u32 = 11u;
const S_STEPS: u32 = 12u;
const S_DONE: u32 = 13u;
const S_TIME: u32 = 14u;
const S_DT: u32 = 15u;
const S_TARGET: u32 = 16u;
const S_DT_NATURAL: u32 = 17u;
const S_NEXT_ID: u32 = 18u;
const S_NB_OVERFLOW: u32 = 19u;
// steps since the salinity transport last ran, and their summed dt (f32 bits)
const S_DISP_STEPS: u32 = 20u;
const S_DISP_DT: u32 = 21u;
// The neighbour list's checks (neighbours.wgsl), for this step, reset by step_begin: the
// largest displacement x* - x^n, x^{n+1} - x* and x^{n+1} - x^n (f32 bits); an h grown
// past its hb at x* and at x^{n+1}; the smallest h at x^n or x* (f32 bits); whether the
// list was built again at x* and at x^{n+1}.
const S_MOVED_PRED: u32 = 22u;
const S_MOVED_NEW: u32 = 23u;
const S_MOVED_STEP: u32 = 24u;
const S_GROWN_PRED: u32 = 25u;
const S_GROWN_NEW: u32 = 26u;
const S_HMIN: u32 = 27u;
const S_RELISTED: u32 = 28u;
const S_RELISTED_NEW: u32 = 30u;
// rebuilds within a step, and sorts, over the run
const S_RELISTS: u32 = 29u;
const S_SORTS: u32 = 31u;
// The sort only when needed (step.wgsl, step_begin): whether this step sorts; a sort
// owed (set at the start); the displacement bound since the last sort (the sum of each
// step's largest, f32 bits) and the smallest h since then; whether the step's particles
// hold a dead one, and how many inflow particles they hold, now and at the last sort.
const S_SORT: u32 = 32u;
const S_MUST_SORT: u32 = 33u;
const S_MOVED_ACC: u32 = 34u;
const S_HMIN_ACC: u32 = 35u;
const S_ANY_DEAD: u32 = 36u;
const S_INFLOW_COUNT: u32 = 37u;
const S_INFLOW_AT_SORT: u32 = 38u;
// the most loop iterations one sea exchange invocation made (sea.wgsl)
const S_SEA_LOOPS: u32 = 39u;
// the sea band's and the near list's counts (sea.wgsl collect; the exchange clears them)
const S_SEA_BAND_N: u32 = 40u;
const S_SEA_NEAR_N: u32 = 41u;
// fluid volume (lo, hi words, units of P.vol_unit) in each volume-holding deletion zone
const S_DEL_VOLUME: u32 = 42u;
// deletion zones that may hold their volume, two of those words each (params.rs twin)
const MAX_HELD_DELETIONS: u32 = 8u;
// fluid particles whose repulsion the gain cap held this step (correct.wgsl; reset by
// step_begin), after the deletion zones' words
const S_GAIN_CAPPED: u32 = 58u;
// the last step's natural step (f32 bits; step_begin), for the flux-matched zones' levels
const S_DT_PREV: u32 = 59u;
// the particles zone_collect listed for the flux-matched zones (boundary.wgsl; heads clears it)
const S_ZONE_LIST_N: u32 = 60u;
const S_ZONE0: u32 = 64u;
