// Counting-sort grid, stage 1: each particle's cell key (dead particles: one past the
// last cell) and its rank in the cell, from the old value of an atomic increment.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_TOTAL]) || atomicLoad(&state[S_SORT]) == 0u) {
        return;
    }
    let q = src[i];
    var key = P.ncells;
    if (q.kind != DEAD) {
        let c = cell_coords(q.pos);
        key = c.y * P.nx + c.x;
    }
    let rank = atomicAdd(&cell_count[key], 1u);
    keyrank[i] = vec2<u32>(key, rank);
}
