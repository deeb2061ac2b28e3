// Counting-sort grid, stage 0: zero the cell counts (ncells + 2 buckets: the cells, the
// dead particles, and a last zero so that the exclusive scan ends with the total).

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let c = index(wid, nwg, lid);
    // a step that does not sort keeps the counts, so the scan gives the same starts
    if (c < P.ncells + 2u && atomicLoad(&state[S_SORT]) != 0u) {
        atomicStore(&cell_count[c], 0u);
    }
}
