// Counting-sort grid, stage 3: every live particle goes to cell_start[key] + rank of the
// other buffer; dead particles are left behind (they sort past the last cell).

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_TOTAL]) || atomicLoad(&state[S_SORT]) == 0u) {
        return;
    }
    let kr = keyrank[i];
    if (kr.x >= P.ncells) {
        return;
    }
    dst[cell_start[kr.x] + kr.y] = src[i];
}

// A step that does not sort (step.wgsl, step_begin) copies the particles in their order:
// all are live, and the neighbour list's indices still hold.
@compute @workgroup_size(64)
fn carry(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_TOTAL]) || atomicLoad(&state[S_SORT]) != 0u) {
        return;
    }
    dst[i] = src[i];
}
