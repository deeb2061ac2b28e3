// Neighbour candidates, once per step after the sort: every real particle and wall ghost
// within (hb_i + hb_j) times the cell margin 1.05 of particle i at x^n, hb = 1.02 h, as
// j | image code << 28, the margins of the CPU path's list (src/cpu/neighbours.rs). The
// stages then loop over this list instead of the grid and keep the pairs within 2 h_ij at
// their own positions: at x* a particle whose h grew by up to 2 % in the step (entering a
// porosity ramp) or that moved by up to 5 % of h still finds all of them.

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let i = index(wid, nwg, lid);
    if (i >= atomicLoad(&state[S_N_LIVE])) {
        return;
    }
    let xi = dst[i].pos;
    let hi = HB_SLACK * dst[i].h;
    var count = 0u;
    let base = i * NB;
    let imgs = make_images(xi, (hi + P.h_max) * CELL_MARGIN);
    for (var k = 0u; k < imgs.n; k = k + 1u) {
        let im = imgs.m[k];
        let ident = is_identity(im);
        let q = img_point(im, xi);
        let c = cell_coords(q);
        let x0 = select(c.x - 1u, 0u, c.x == 0u);
        let x1 = min(c.x + 1u, P.nx - 1u);
        let y0 = select(c.y - 1u, 0u, c.y == 0u);
        let y1 = min(c.y + 1u, P.ny - 1u);
        for (var row = y0; row <= y1; row = row + 1u) {
            let lo = cell_start[row * P.nx + x0];
            let hi_ = cell_start[row * P.nx + x1 + 1u];
            for (var j = lo; j < hi_; j = j + 1u) {
                if (ident && j == i) {
                    continue;
                }
                let d = q - dst[j].pos;
                let reach = (hi + HB_SLACK * dst[j].h) * CELL_MARGIN;
                if (dot(d, d) >= reach * reach) {
                    continue;
                }
                if (count < NB) {
                    nbr[base + count] = j | (im.code << 28u);
                    count = count + 1u;
                } else {
                    atomicStore(&state[S_NB_OVERFLOW], 1u);
                }
            }
        }
    }
    nbr_count[i] = count;
}
