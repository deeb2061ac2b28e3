// ---- material map ----
struct Local {
    eps: f32,
    invk: f32,
    g_full_h2: f32,
    disp: vec2<f32>,
    disp_ab: vec2<f32>,
}

fn in_polygon(p: vec2<f32>, start: u32, count: u32) -> bool {
    var inside = false;
    var j = start + count - 1u;
    for (var i = start; i < start + count; i = i + 1u) {
        let a = verts[i];
        let b = verts[j];
        if ((a.y > p.y) != (b.y > p.y)) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if (p.x < x) {
                inside = !inside;
            }
        }
        j = i;
    }
    return inside;
}

fn seg_dist(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> f32 {
    let v = b - a;
    let l2 = dot(v, v);
    var t = 0.0;
    if (l2 > 0.0) {
        t = clamp(dot(p - a, v) / l2, 0.0, 1.0);
    }
    return length(p - a - t * v);
}

fn material_at(p: vec2<f32>) -> Local {
    for (var k = 0u; k < P.n_media; k = k + 1u) {
        let m = media[k];
        if (p.x >= m.bbox.x && p.x <= m.bbox.z && p.y >= m.bbox.y && p.y <= m.bbox.w && in_polygon(p, m.vert_start, m.vert_count)) {
            return Local(m.eps, m.invk, m.g_full_h2, vec2<f32>(m.disp_l, m.disp_t), vec2<f32>(m.disp_a, m.disp_b));
        }
    }
    // open water: within a ramp width outside a ramp edge, eps and drag ramp from the
    // medium's values to open water (src/material.rs)
    var best_d = 1e30;
    var best = 0xffffffffu;
    for (var k = 0u; k < P.n_media; k = k + 1u) {
        let m = media[k];
        if (m.ramp_width <= 0.0) {
            continue;
        }
        var d = 1e30;
        for (var e = m.edge_start; e < m.edge_start + m.edge_count; e = e + 1u) {
            let ed = ramp_edges[e];
            d = min(d, seg_dist(p, ed.xy, ed.zw));
        }
        if (d < m.ramp_width && d < best_d) {
            best_d = d;
            best = k;
        }
    }
    if (best != 0xffffffffu) {
        let m = media[best];
        let t = 1.0 - best_d / m.ramp_width;
        return Local(1.0 + t * (m.eps - 1.0), t * m.invk, P.open_g_full_h2, t * vec2<f32>(m.disp_l, m.disp_t), vec2<f32>(P.open_disp_a, P.open_disp_b));
    }
    return Local(1.0, 0.0, P.open_g_full_h2, vec2<f32>(0.0, 0.0), vec2<f32>(P.open_disp_a, P.open_disp_b));
}
