// Per-step bookkeeping on the GPU, so that no step needs the CPU: dispatch sizes, the
// reductions the time step needs (largest speed, fluid extent, blow-up check), the time
// step itself (the limits of src/limits.rs), and the clock.

fn set_args(n: u32) {
    let groups = (n + WG - 1u) / WG;
    let x = max(min(groups, 65535u), 1u);
    args[0] = x;
    args[1] = max((groups + x - 1u) / x, 1u);
    args[2] = 1u;
}

// before the sort: the dispatch covers every particle, dead and new included
@compute @workgroup_size(1)
fn args_total() {
    set_args(atomicLoad(&state[S_N_TOTAL]));
}

// after the sort: only the live particles remain (a step that did not sort has them all,
// or is a step that does not run, whose counts the next step's sort needs)
@compute @workgroup_size(1)
fn args_live() {
    if (atomicLoad(&state[S_SORT]) == 0u) {
        set_args(atomicLoad(&state[S_N_LIVE]));
        return;
    }
    let n = cell_start[P.ncells];
    atomicStore(&state[S_N_TOTAL], n);
    atomicStore(&state[S_N_LIVE], n);
    set_args(n);
}

@compute @workgroup_size(1)
fn reduce_clear() {
    atomicStore(&state[S_UMAX], 0u);
    atomicStore(&state[S_YMIN], ord(1e30));
    atomicStore(&state[S_YMAX], ord(-1e30));
    atomicStore(&state[S_ANY_DEAD], 0u);
    atomicStore(&state[S_INFLOW_COUNT], 0u);
    for (var k = 0u; k < min(P.n_deletions, MAX_HELD_DELETIONS); k = k + 1u) {
        atomicStore(&state[S_DEL_VOLUME + 2u * k], 0u);
        atomicStore(&state[S_DEL_VOLUME + 2u * k + 1u], 0u);
    }
}

// over the (sorted, live) particles of the previous step's end
@compute @workgroup_size(64)
fn reduce(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_TOTAL])) {
        return;
    }
    let q = src[i];
    // what the sort's decision needs: a particle removed, or an inflow particle turned fluid
    if (q.kind == DEAD) {
        atomicStore(&state[S_ANY_DEAD], 1u);
    } else if (q.kind == INFLOW) {
        atomicAdd(&state[S_INFLOW_COUNT], 1u);
    }
    if (q.kind != FLUID) {
        return;
    }
    // the volume in each volume-holding deletion zone (the CPU's boundary::open_deletions)
    for (var k = 0u; k < min(P.n_deletions, MAX_HELD_DELETIONS); k = k + 1u) {
        let d = deletions[k];
        if (d.hold != 0u && q.pos.x >= d.x0 && q.pos.x <= d.x1) {
            let add = u32(round(q.vp / P.vol_unit));
            let old = atomicAdd(&state[S_DEL_VOLUME + 2u * k], add);
            if (old + add < old) {
                atomicAdd(&state[S_DEL_VOLUME + 2u * k + 1u], 1u);
            }
        }
    }
    let speed = length(q.vel) / q.eps;
    let finite = speed == speed && abs(q.pos.x) < 1e30 && abs(q.pos.y) < 1e30 && abs(q.p) < 1e30 && speed < 1e30;
    // through a closed wall by more than dx / 4 (src/probe.rs, through_wall)
    let tol = 0.5 * P.wall_spacing;
    let through = (P.walls.x != 2u && q.pos.x < P.domain_min.x - tol)
        || (P.walls.y != 2u && q.pos.x > P.domain_max.x + tol)
        || (P.walls.z != 2u && q.pos.y < P.domain_min.y - tol)
        || (P.walls.w != 2u && q.pos.y > P.domain_max.y + tol);
    if (!finite || speed > P.speed_limit || through) {
        atomicStore(&state[S_UNSTABLE], 1u);
        atomicStore(&state[S_UNSTABLE_ID], q.id);
        return;
    }
    // each atomic only where the value would change the word: every particle's atomic on
    // the same three words serialises on a GPU
    atomic_max_f(S_UMAX, speed);
    atomic_min_u(S_YMIN, ord(q.pos.y));
    atomic_max_u(S_YMAX, ord(q.pos.y));
}

// where F of open water's pressure-lag limit is largest (src/limits.rs LAG_KAPPA_MAX)
const LAG_KAPPA_MAX: f32 = 1.1832;

// H^(3/2) F(max(pi H / W, LAG_KAPPA_MAX)) of open water's pressure-lag limit
// (src/limits.rs lag_shape)
fn lag_shape(depth: f32, width: f32) -> f32 {
    let k = max(3.14159265 * depth / width, LAG_KAPPA_MAX);
    let q = 1.57079633;
    return depth * sqrt(depth) * sqrt(k * tanh(k)) / (k * k + q * q);
}

@compute @workgroup_size(1)
fn step_begin() {
    // a step that does not run (the batch is done) neither sorts nor drops the particles
    // added by the last step that ran (args_live keeps the counts when S_SORT is 0)
    atomicStore(&state[S_SORT], 0u);
    if (done()) {
        return;
    }
    if (atomicLoad(&state[S_UNSTABLE]) != 0u) {
        atomicStore(&state[S_DONE], 1u);
        return;
    }
    // the last step's natural step, which the flux-matched zones' levels take (the CPU
    // path's RunState::last_dt)
    atomicStore(&state[S_DT_PREV], atomicLoad(&state[S_DT_NATURAL]));
    let time = bitcast<f32>(atomicLoad(&state[S_TIME]));
    let target_t = bitcast<f32>(atomicLoad(&state[S_TARGET]));
    let remaining = target_t - time;
    if (remaining <= 1e-6 * abs(target_t) + 1e-12) {
        atomicStore(&state[S_DONE], 1u);
        return;
    }
    var dt = P.dt_fixed;
    if (dt <= 0.0) {
        dt = P.dt_static;
        let ymin = unord(atomicLoad(&state[S_YMIN]));
        let ymax = unord(atomicLoad(&state[S_YMAX]));
        let depth = max(ymax - ymin + P.dx, P.water_depth0);
        if (P.open_coef > 0.0) {
            dt = min(dt, P.open_coef / sqrt(depth));
        }
        if (P.porous_coef > 0.0) {
            dt = min(dt, P.porous_coef / depth);
        }
        if (P.lag_coef > 0.0) {
            dt = min(dt, P.lag_coef / lag_shape(depth, P.lag_width));
        }
        let u = bitcast<f32>(atomicLoad(&state[S_UMAX]));
        if (u > 0.0) {
            dt = min(dt, P.cfl * P.h_factor * P.dx / u);
        }
        let dmax = P.molecular_diffusion + P.disp_max * u;
        if (P.has_salt != 0u && dmax > 0.0) {
            dt = min(dt, P.disp_coef / dmax);
        }
        atomicStore(&state[S_DT_NATURAL], bitcast<u32>(dt));
        // a remainder under 1e-3 of a step is the f32 clock's round-off from the last
        // batch, not a step to take (a step that short makes a huge pressure where a sink
        // or the drag needs one step to act)
        if (remaining < 1e-3 * dt) {
            atomicStore(&state[S_DONE], 1u);
            return;
        }
        // land on the target in equal steps, none shorter than half the natural one
        // (src/limits.rs, landing; the f32 ratio's rounding allowed for)
        if (remaining <= dt) {
            dt = remaining;
        } else if (remaining < LANDING_SPLIT_MAX * dt) {
            dt = remaining / ceil(remaining / dt * (1.0 - 1e-6));
        }
    } else {
        atomicStore(&state[S_DT_NATURAL], bitcast<u32>(dt));
    }
    atomicStore(&state[S_DT], bitcast<u32>(dt));
    // Sort only when needed (the CPU path's CpuSim::needs_sort): when particles were
    // added, removed or changed kind, when the last step rebuilt the neighbour list within
    // it or grew an h past the list's margin, or when the list would not hold through this
    // step, its forecast displacement
    // 2 dt u_max RESORT_SPEED_SLACK added to the bound since the last sort. Otherwise the
    // particles keep their order (grid_scatter.wgsl, carry) and the list its entries.
    let reach = list_margin(bitcast<f32>(atomicLoad(&state[S_HMIN_ACC])));
    let moved = bitcast<f32>(atomicLoad(&state[S_MOVED_ACC]));
    let umax = bitcast<f32>(atomicLoad(&state[S_UMAX]));
    let sort = atomicLoad(&state[S_MUST_SORT]) != 0u
        || atomicLoad(&state[S_ANY_DEAD]) != 0u
        || atomicLoad(&state[S_N_TOTAL]) != atomicLoad(&state[S_N_LIVE])
        || atomicLoad(&state[S_INFLOW_COUNT]) != atomicLoad(&state[S_INFLOW_AT_SORT])
        || atomicLoad(&state[S_RELISTED]) != 0u
        || atomicLoad(&state[S_RELISTED_NEW]) != 0u
        || atomicLoad(&state[S_GROWN_NEW]) != 0u
        || !(moved + 2.0 * dt * RESORT_SPEED_SLACK * umax <= reach);
    atomicStore(&state[S_SORT], select(0u, 1u, sort));
    if (sort) {
        atomicStore(&state[S_MUST_SORT], 0u);
        atomicStore(&state[S_MOVED_ACC], 0u);
        atomicStore(&state[S_HMIN_ACC], bitcast<u32>(1e30));
        atomicStore(&state[S_INFLOW_AT_SORT], atomicLoad(&state[S_INFLOW_COUNT]));
        atomicAdd(&state[S_SORTS], 1u);
    }
    // this step's checks of the list (neighbours.wgsl)
    for (var w = S_MOVED_PRED; w <= S_RELISTED; w = w + 1u) {
        atomicStore(&state[w], 0u);
    }
    atomicStore(&state[S_RELISTED_NEW], 0u);
    atomicStore(&state[S_HMIN], bitcast<u32>(1e30));
    atomicStore(&state[S_GAIN_CAPPED], 0u);
    if (P.has_salt != 0u) {
        atomicAdd(&state[S_DISP_STEPS], 1u);
        let acc = bitcast<f32>(atomicLoad(&state[S_DISP_DT]));
        atomicStore(&state[S_DISP_DT], bitcast<u32>(acc + dt));
    }
}

@compute @workgroup_size(1)
fn step_end() {
    if (done()) {
        return;
    }
    let time = bitcast<f32>(atomicLoad(&state[S_TIME]));
    atomicStore(&state[S_TIME], bitcast<u32>(time + dt_now()));
    atomicAdd(&state[S_STEPS], 1u);
    if (disp_due()) {
        atomicStore(&state[S_DISP_STEPS], 0u);
        atomicStore(&state[S_DISP_DT], 0u);
    }
    let added = atomicExchange(&state[S_N_NEW], 0u);
    atomicAdd(&state[S_N_TOTAL], added);
    // the bounds since the last sort
    let moved = bitcast<f32>(atomicLoad(&state[S_MOVED_ACC])) + bitcast<f32>(atomicLoad(&state[S_MOVED_STEP]));
    atomicStore(&state[S_MOVED_ACC], bitcast<u32>(moved));
    let hmin = min(bitcast<f32>(atomicLoad(&state[S_HMIN_ACC])), bitcast<f32>(atomicLoad(&state[S_HMIN])));
    atomicStore(&state[S_HMIN_ACC], bitcast<u32>(hmin));
}
