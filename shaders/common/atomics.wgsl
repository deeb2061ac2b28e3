// Atomics on the state words, the invocation index, the clock, and the two-f32 sums' 1.
fn index(wid: vec3<u32>, nwg: vec3<u32>, lid: vec3<u32>) -> u32 {
    return (wid.y * nwg.x + wid.x) * WG + lid.x;
}

// state[w] = max(state[w], v) for v >= 0 (f32 bits order as u32 there); the load first
// spares most invocations the atomic
fn atomic_max_f(w: u32, v: f32) {
    if (v > bitcast<f32>(atomicLoad(&state[w]))) {
        atomicMax(&state[w], bitcast<u32>(v));
    }
}

fn atomic_min_f(w: u32, v: f32) {
    if (v < bitcast<f32>(atomicLoad(&state[w]))) {
        atomicMin(&state[w], bitcast<u32>(v));
    }
}

// the same for words that hold u32 order (ord of an f32 of any sign)
fn atomic_max_u(w: u32, v: u32) {
    if (v > atomicLoad(&state[w])) {
        atomicMax(&state[w], v);
    }
}

fn atomic_min_u(w: u32, v: u32) {
    if (v < atomicLoad(&state[w])) {
        atomicMin(&state[w], v);
    }
}

fn done() -> bool {
    return atomicLoad(&state[S_DONE]) != 0u;
}

// Whether invocation i has a live particle to work on in a step that is still running.
fn stepping(i: u32) -> bool {
    return i < atomicLoad(&state[S_N_LIVE]) && !done();
}



fn dt_now() -> f32 {
    return bitcast<f32>(atomicLoad(&state[S_DT]));
}

// this step runs the salinity transport (step_begin has counted it)
fn disp_due() -> bool {
    return atomicLoad(&state[S_DISP_STEPS]) >= P.disp_every;
}

// ordered u32 encoding of an f32 (monotone for all finite values), for atomicMin/Max
fn ord(v: f32) -> u32 {
    let b = bitcast<u32>(v);
    if ((b & 0x80000000u) != 0u) {
        return ~b;
    }
    return b | 0x80000000u;
}

fn unord(u: u32) -> f32 {
    if ((u & 0x80000000u) != 0u) {
        return bitcast<f32>(u & 0x7fffffffu);
    }
    return bitcast<f32>(~u);
}

// the 1 of ds.wgsl's two-sum, from the parameters: a value the compiler cannot see
fn ds_one() -> f32 {
    return P.one;
}
