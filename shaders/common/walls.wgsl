// ---- wall images (src/cpu/walls.rs) ----
struct Image {
    flip: vec2<f32>,
    // wall position per axis (used where flipped)
    w: vec2<f32>,
    visc_sign: vec2<f32>,
    // flip x | flip y << 1 | right wall << 2 | top wall << 3 (0: the particle itself)
    code: u32,
}

struct Images {
    m: array<Image, 9>,
    n: u32,
}

fn sign_x(kind: u32) -> vec2<f32> {
    if (kind == 0u) {
        return vec2<f32>(-1.0, -1.0);
    }
    return vec2<f32>(-1.0, 1.0);
}

fn sign_y(kind: u32) -> vec2<f32> {
    if (kind == 0u) {
        return vec2<f32>(-1.0, -1.0);
    }
    return vec2<f32>(1.0, -1.0);
}

fn make_images(x: vec2<f32>, reach: f32) -> Images {
    var out: Images;
    out.m[0] = Image(vec2<f32>(0.0, 0.0), vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), 0u);
    var n = 1u;
    var xw: array<vec2<f32>, 2>;
    var xs: array<vec2<f32>, 2>;
    var xc: array<u32, 2>;
    var nx = 0u;
    var yw: array<vec2<f32>, 2>;
    var ys: array<vec2<f32>, 2>;
    var yc: array<u32, 2>;
    var ny = 0u;
    if (P.walls.x != 2u && x.x - P.domain_min.x < reach) {
        xw[nx] = vec2<f32>(P.domain_min.x, 0.0);
        xs[nx] = sign_x(P.walls.x);
        xc[nx] = 1u;
        nx = nx + 1u;
    }
    if (P.walls.y != 2u && P.domain_max.x - x.x < reach) {
        xw[nx] = vec2<f32>(P.domain_max.x, 0.0);
        xs[nx] = sign_x(P.walls.y);
        xc[nx] = 1u | 4u;
        nx = nx + 1u;
    }
    if (P.walls.z != 2u && x.y - P.domain_min.y < reach) {
        yw[ny] = vec2<f32>(0.0, P.domain_min.y);
        ys[ny] = sign_y(P.walls.z);
        yc[ny] = 2u;
        ny = ny + 1u;
    }
    if (P.walls.w != 2u && P.domain_max.y - x.y < reach) {
        yw[ny] = vec2<f32>(0.0, P.domain_max.y);
        ys[ny] = sign_y(P.walls.w);
        yc[ny] = 2u | 8u;
        ny = ny + 1u;
    }
    for (var a = 0u; a < nx; a = a + 1u) {
        out.m[n] = Image(vec2<f32>(1.0, 0.0), xw[a], xs[a], xc[a]);
        n = n + 1u;
    }
    for (var b = 0u; b < ny; b = b + 1u) {
        out.m[n] = Image(vec2<f32>(0.0, 1.0), yw[b], ys[b], yc[b]);
        n = n + 1u;
    }
    for (var a = 0u; a < nx; a = a + 1u) {
        for (var b = 0u; b < ny; b = b + 1u) {
            out.m[n] = Image(vec2<f32>(1.0, 1.0), vec2<f32>(xw[a].x, yw[b].y), xs[a] * ys[b], xc[a] | yc[b]);
            n = n + 1u;
        }
    }
    out.n = n;
    return out;
}

// The image a neighbour-list entry names (see make_images for the code).
fn image_of(code: u32) -> Image {
    var im: Image;
    im.code = code;
    im.flip = vec2<f32>(f32(code & 1u), f32((code >> 1u) & 1u));
    let right = (code & 4u) != 0u;
    let top = (code & 8u) != 0u;
    im.w = vec2<f32>(select(P.domain_min.x, P.domain_max.x, right), select(P.domain_min.y, P.domain_max.y, top));
    var sg = vec2<f32>(1.0, 1.0);
    if ((code & 1u) != 0u && !is_sea_code(code)) {
        sg = sg * sign_x(select(P.walls.x, P.walls.y, right));
    }
    if ((code & 2u) != 0u) {
        sg = sg * sign_y(select(P.walls.z, P.walls.w, top));
    }
    im.visc_sign = sg;
    return im;
}

// Whether image `code` mirrors across a sea face of ghosts (src/walls.rs, Image::sea):
// its ghost carries the sea's pressure (0 against the reference) and its particle's
// velocity unmirrored.
fn is_sea_code(code: u32) -> bool {
    return P.face != 0u && (code & 1u) != 0u && ((code & 4u) != 0u) == (P.face == 2u);
}

// Position of neighbour j at the predicted positions: the ghost of image `code` is
// mirrored in the frame that falls with dt^2 s_j g (src/cpu/mod.rs, At::fall), and g_off
// is g . (x_ghost - x_j), the hydrostatic continuation of its pressure, never below its
// particle's own (a ghost above a closed top keeps the top row's pressure). Under the
// hydrostatic reference, g is j's scaled gravity and the continuation of p' is unfloored
// (src/cpu/search.rs, pair); `sea` marks a ghost across a sea face of ghosts.
// eta^2 / h^2 of the regularised 1 / (r^2 + eta^2) (src/kernel.rs ETA2)
const ETA2: f32 = 1e-6;

struct Seen {
    x: vec2<f32>,
    g_off: f32,
    sea: bool,
}

fn seen_at_predicted(code: u32, wj: Pred, g: vec2<f32>, dt: f32) -> Seen {
    if (code == 0u) {
        return Seen(wj.xs, 0.0, false);
    }
    let fall = dt * dt * wj.s * g;
    let base = wj.xs - fall;
    let m = img_point(image_of(code), base);
    var off = dot(g, m - base);
    if (P.ref_on == 0u) {
        off = max(off, 0.0);
    }
    return Seen(m + fall, off, P.ref_on != 0u && is_sea_code(code));
}

// A pair (i, j) at x_i - x_j = d with the mean smoothing length h_ij: `ok` when j is
// within 2 h_ij and not on top of i (src/cpu/mod.rs, for_neighbours).
struct Pair {
    d: vec2<f32>,
    r: f32,
    r2: f32,
    hij: f32,
    ok: bool,
}

fn pair(d: vec2<f32>, hi: f32, hj: f32) -> Pair {
    let hij = 0.5 * (hi + hj);
    let r2 = dot(d, d);
    let r = sqrt(r2);
    return Pair(d, r, r2, hij, r2 < 4.0 * hij * hij && r >= 1e-9 * hij);
}

// Neighbour slot sl of particle i at the predicted positions x* (divergence, correct): the
// neighbour j and its image code, its predicted fields, where i sees it, and the pair
// from i at xi with smoothing length hi.
struct SlotAtPredicted {
    j: u32,
    code: u32,
    wj: Pred,
    seen: Seen,
    pr: Pair,
}

fn slot_at_predicted(i: u32, sl: u32, xi: vec2<f32>, hi: f32, dt: f32) -> SlotAtPredicted {
    let entry = nb_entry(i, sl);
    let wj = pred(entry.x);
    let seen = seen_at_predicted(entry.y, wj, gravity_of(dst[entry.x].rho), dt);
    return SlotAtPredicted(entry.x, entry.y, wj, seen, pair(xi - seen.x, hi, wj.h_s));
}

// Neighbour slot sl of particle i at the particles' positions x^n (predictor, dispersion):
// the neighbour j, its image's velocity signs (1 for j itself), and the pair from i at xi
// with smoothing length hi.
struct SlotAtPositions {
    j: u32,
    visc_sign: vec2<f32>,
    pr: Pair,
}

fn slot_at_positions(i: u32, sl: u32, xi: vec2<f32>, hi: f32) -> SlotAtPositions {
    let entry = nb_entry(i, sl);
    let j = entry.x;
    var xj = dst[j].pos;
    var sign = vec2<f32>(1.0, 1.0);
    if (entry.y != 0u) {
        let im = image_of(entry.y);
        xj = img_point(im, xj);
        sign = im.visc_sign;
    }
    return SlotAtPositions(j, sign, pair(xi - xj, hi, dst[j].h));
}

fn is_identity(im: Image) -> bool {
    return im.flip.x == 0.0 && im.flip.y == 0.0;
}

fn img_point(im: Image, x: vec2<f32>) -> vec2<f32> {
    return select(x, 2.0 * im.w - x, im.flip != vec2<f32>(0.0, 0.0));
}

fn img_vel_free(im: Image, u: vec2<f32>) -> vec2<f32> {
    var flip = im.flip != vec2<f32>(0.0, 0.0);
    // a sea face's ghost keeps its particle's velocity across the face
    flip.x = flip.x && !is_sea_code(im.code);
    return select(u, -u, flip);
}

// ---- Lennard-Jones wall force (eq 14) ----
fn lj_add(d: vec2<f32>, v_l: f32) -> vec2<f32> {
    let r2 = dot(d, d);
    let rc2 = P.r_c * P.r_c;
    if (r2 > 0.0 && r2 <= rc2) {
        let q2 = rc2 / r2;
        return v_l * (q2 * q2 - q2) / r2 * d;
    }
    return vec2<f32>(0.0, 0.0);
}

// src/cpu/walls.rs capped_wall_kick: the wall leaves a particle moving away along its
// force at most as fast as it approached (w, its velocity after the other forces, reversed)
// plus sqrt(lj_floor)
fn capped_wall_kick(a: vec2<f32>, w: vec2<f32>, dt: f32) -> vec2<f32> {
    let mag = length(a);
    if (mag == 0.0) {
        return a;
    }
    let wn = dot(w, a) / mag;
    let limit = max(max(-wn, 0.0) + sqrt(P.lj_floor) - wn, 0.0);
    if (mag * dt <= limit) {
        return a;
    }
    return a * (limit / (mag * dt));
}

fn lennard_jones(x: vec2<f32>, v_l: f32) -> vec2<f32> {
    var f = vec2<f32>(0.0, 0.0);
    let s = P.wall_spacing;
    let rc = P.r_c;
    let nxv = i32(round((P.domain_max.x - P.domain_min.x) / s));
    let nyv = i32(round((P.domain_max.y - P.domain_min.y) / s));
    let wys = array<f32, 2>(P.domain_min.y, P.domain_max.y);
    let wyk = array<u32, 2>(P.walls.z, P.walls.w);
    for (var w = 0; w < 2; w = w + 1) {
        if (wyk[w] == 2u || abs(x.y - wys[w]) > rc) {
            continue;
        }
        let k0 = max(i32(floor((x.x - rc - P.domain_min.x) / s)), 0);
        let k1 = min(i32(ceil((x.x + rc - P.domain_min.x) / s)), nxv);
        for (var k = k0; k <= k1; k = k + 1) {
            f = f + lj_add(vec2<f32>(x.x - (P.domain_min.x + f32(k) * s), x.y - wys[w]), v_l);
        }
    }
    let wxs = array<f32, 2>(P.domain_min.x, P.domain_max.x);
    let wxk = array<u32, 2>(P.walls.x, P.walls.y);
    let kb = select(1, 0, P.walls.z == 2u);
    let kt = select(nyv - 1, nyv, P.walls.w == 2u);
    for (var w = 0; w < 2; w = w + 1) {
        // a sea face of ghosts has no wall force: the water passes through it
        if (wxk[w] == 2u || abs(x.x - wxs[w]) > rc || P.face == u32(w) + 1u) {
            continue;
        }
        let k0 = max(i32(floor((x.y - rc - P.domain_min.y) / s)), kb);
        let k1 = min(i32(ceil((x.y + rc - P.domain_min.y) / s)), kt);
        for (var k = k0; k <= k1; k = k + 1) {
            f = f + lj_add(vec2<f32>(x.x - wxs[w], x.y - (P.domain_min.y + f32(k) * s)), v_l);
        }
    }
    return f;
}
