//! The GPU path's shader sources: every WGSL module parses and validates, the structs and
//! constants shared with Rust agree with their twins (these need no adapter), and the
//! two-f32 sums of ds.wgsl keep their low word on the adapter wgpu finds (lavapipe in CI,
//! with EISPH_REQUIRE_GPU=1 so that a missing adapter fails; "skipped" without one).

mod common;

use eisph::gpu::context::for_test;
use eisph::params;

fn naga_module(src: &str, name: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    module
}

#[test]
fn every_shader_parses_and_validates() {
    for (name, _, _) in eisph::gpu::STAGES {
        naga_module(&eisph::gpu::stage_source(name).unwrap(), name);
    }
    naga_module(eisph::gpu::PREFIX_SUM, "prefix_sum");
}

/// Size and member offsets of a WGSL struct, from naga's layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (h, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, .. } = &ty.inner {
                let m = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect();
                return (layouter[h].size, m);
            }
        }
    }
    panic!("no struct {name}");
}

macro_rules! check_twin {
    ($module:expr, $wgsl:literal, $rust:ty, [$($field:ident),* $(,)?]) => {{
        let (size, members) = wgsl_layout($module, $wgsl);
        assert_eq!(size as usize, std::mem::size_of::<$rust>(), "{} size", $wgsl);
        let rust: Vec<(String, u32)> = vec![$((stringify!($field).to_string(), std::mem::offset_of!($rust, $field) as u32)),*];
        assert_eq!(members, rust, "{} members and offsets", $wgsl);
    }};
}

/// The value of a u32 `const` of a WGSL module.
fn wgsl_const(module: &naga::Module, name: &str) -> naga::Literal {
    let c = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name}"))
        .1;
    match module.global_expressions[c.init] {
        naga::Expression::Literal(v) => v,
        ref e => panic!("const {name} is {e:?}"),
    }
}

fn wgsl_u32_const(module: &naga::Module, name: &str) -> u32 {
    match wgsl_const(module, name) {
        naga::Literal::U32(v) => v,
        v => panic!("const {name} is {v:?}"),
    }
}

/// The state words and limits that shaders/common/ writes out as constants agree with their
/// Rust twins (src/params.rs), which the host reads and sizes by.
#[test]
fn wgsl_state_words_match_their_rust_twins() {
    let m = naga_module(&eisph::gpu::stage_source("step").unwrap(), "step");
    for (name, rust) in [
        ("S_N_TOTAL", params::state::N_TOTAL),
        ("S_N_LIVE", params::state::N_LIVE),
        ("S_OVERFLOW", params::state::OVERFLOW),
        ("S_UNSTABLE", params::state::UNSTABLE),
        ("S_UNSTABLE_ID", params::state::UNSTABLE_ID),
        ("S_NB_OVERFLOW", params::state::NB_OVERFLOW),
        ("S_SORT", params::state::SORT),
        ("S_MUST_SORT", params::state::MUST_SORT),
        ("S_SEA_LOOPS", params::state::SEA_LOOPS),
        ("S_DEL_VOLUME", params::state::DEL_VOLUME),
        ("S_GAIN_CAPPED", params::state::GAIN_CAPPED),
        ("S_DT_PREV", params::state::DT_PREV),
        ("S_ZONE_LIST_N", params::state::ZONE_LIST_N),
        ("S_ZONE0", params::state::ZONE0),
        ("MAX_HELD_DELETIONS", params::MAX_HELD_DELETIONS),
    ] {
        assert_eq!(wgsl_u32_const(&m, name) as usize, rust, "{name}");
    }
    assert_eq!(
        wgsl_const(&m, "SHIFT_SURFACE"),
        naga::Literal::F32(eisph::cpu::correct::SHIFT_SURFACE as f32),
        "SHIFT_SURFACE"
    );
    assert_eq!(
        wgsl_const(&m, "LAG_KAPPA_MAX"),
        naga::Literal::F32(eisph::limits::LAG_KAPPA_MAX as f32),
        "LAG_KAPPA_MAX"
    );
    let sea = naga_module(&eisph::gpu::stage_source("sea").unwrap(), "sea");
    assert_eq!(
        wgsl_const(&sea, "FACE_MIN_GAP"),
        naga::Literal::F32(eisph::sea::FACE_MIN_GAP as f32),
        "FACE_MIN_GAP"
    );
}

#[test]
fn wgsl_structs_match_their_rust_twins() {
    let m = naga_module(&eisph::gpu::stage_source("predictor").unwrap(), "predictor");
    check_twin!(
        &m,
        "Params",
        params::GpuParams,
        [
            domain_min,
            domain_max,
            gravity,
            grid_origin,
            cell,
            nx,
            ny,
            ncells,
            h_factor,
            dx,
            h_max,
            g_abs,
            rho_f,
            rho_s,
            mu_f,
            mu_s,
            walls,
            wall_spacing,
            r_c,
            lj_floor,
            sweeps,
            drag_semi,
            fs_mode,
            fs_threshold,
            n_media,
            open_g_full_h2,
            n_zones,
            n_deletions,
            capacity,
            dt_fixed,
            cfl,
            dt_static,
            open_coef,
            porous_coef,
            water_depth0,
            vol_unit,
            speed_limit,
            has_salt,
            salt_paper_weight,
            disp_harmonic,
            molecular_diffusion,
            open_disp_a,
            open_disp_b,
            disp_coef,
            disp_max,
            grad_capped,
            repulsion_cap,
            cap_porous_only,
            n_sinks,
            sea_side,
            sea_level,
            sea_salinity,
            sea_rho,
            sea_c,
            sea_lc,
            sea_band_h,
            sea_surface_ksum,
            sea_sx,
            sea_sy,
            sea_vp,
            sea_columns,
            disp_every,
            p_clamp,
            one,
            shift_a,
            density_relaxation,
            kernel,
            rep_stab,
            face,
            ref_on,
            ref_rho,
            ref_level,
            face_rows,
            lag_coef,
            lag_width,
            pad8,
            pad9,
        ]
    );
    check_twin!(
        &m,
        "Particle",
        params::Particle,
        [pos, vel, p, c, rho, m, vp, eps, invk, h, kind, zone, id, vp0, sea_acc, h_list]
    );
    check_twin!(
        &m,
        "Work",
        params::GpuWork,
        [
            xs, us, eps_s, invk_s, h_s, gfull_s, s, div, a_diag, ksum, rhs, gamma, sea_alpha,
            sea_p, sea_q, pad
        ]
    );
    check_twin!(
        &m,
        "Medium",
        params::Medium,
        [
            bbox, eps, invk, ramp_width, g_full_h2, vert_start, vert_count, edge_start, edge_count,
            disp_l, disp_t, disp_a, disp_b
        ]
    );
    check_twin!(
        &m,
        "Zone",
        params::Zone,
        [
            a,
            n,
            v,
            thickness,
            salinity,
            rho,
            vp,
            p_mode,
            p_value,
            head_coef,
            head_b,
            head_offset,
            probe_start,
            probe_count,
            row_s,
            t,
            lane_w,
            fm_coef,
            fm_bin,
            fm_len,
            level_lo,
            pad
        ]
    );
    check_twin!(
        &m,
        "Deletion",
        params::Deletion,
        [x0, x1, above, hold, t_lo, t_hi, pad]
    );
    check_twin!(
        &m,
        "Sink",
        params::Sink,
        [pos, rate, method, zeta, cycle, salinity, deleted, int_q, extracted, salt, pad]
    );
    check_twin!(
        &m,
        "SeaHead",
        params::SeaHead,
        [
            int_out,
            int_in,
            deleted,
            inserted,
            held,
            held_salt,
            salt_in,
            salt_out,
            ppe,
            deleted_count,
            inserted_count
        ]
    );
    let s = naga_module(eisph::gpu::PREFIX_SUM, "prefix_sum");
    check_twin!(
        &s,
        "Level",
        params::Level,
        [offset_in, n_in, offset_out, gate]
    );
}

/// The GPU budgets (sinks, sea boundary) are two-f32 sums, ds.wgsl's `ds_add`. Adding
/// 1e-7 twenty thousand times to 1 in plain f32 gives 1.00238 (each add rounds to one unit
/// of 1.19e-7); kept in two words, the sum is 1.002 to about 1e-10 (the low word's own
/// rounding, 2e4 x 2^-48 at most). A compiler that reassociates the two-sum ((a + b) - a
/// folded to b) loses the low word: lavapipe did, until ds.wgsl multiplied its partial sums
/// by a run-time 1 (measured then: 1.0023842, the plain sum). (2e4, not more: lavapipe
/// stops a shader's loops after 65 535 iterations in all, silently.)
#[test]
fn two_float_sums_keep_their_low_word() {
    let Some(ctx) = for_test("two_float_sums_keep_their_low_word") else {
        return;
    };
    let src = format!(
        "{}\n{}",
        eisph::gpu::PIECES
            .iter()
            .find(|(n, _)| *n == "ds")
            .unwrap()
            .1,
        r#"
@group(0) @binding(0) var<storage, read> input: array<f32>;
@group(0) @binding(1) var<storage, read_write> output: array<vec2<f32>>;
fn ds_one() -> f32 {
    return input[3];
}
@compute @workgroup_size(1)
fn main() {
    var acc = vec2<f32>(input[0], 0.0);
    let n = u32(input[2]);
    for (var k = 0u; k < n; k = k + 1u) {
        acc = ds_add(acc, input[1]);
    }
    var plain = input[0];
    for (var k = 0u; k < n; k = k + 1u) {
        plain = plain + input[1];
    }
    output[0] = acc;
    output[1] = vec2<f32>(plain, 0.0);
}
"#
    );
    let dev = &ctx.device;
    let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("ds test"),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("ds test"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    use wgpu::util::DeviceExt;
    let input: [f32; 4] = [1.0, 1e-7, 2e4, 1.0];
    let bytes: Vec<u8> = input.iter().flat_map(|v| v.to_le_bytes()).collect();
    let inp = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("ds in"),
        contents: &bytes,
        usage: wgpu::BufferUsages::STORAGE,
    });
    let out = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ds out"),
        size: 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let back = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ds back"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("ds test"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: inp.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: out.as_entire_binding(),
            },
        ],
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &back, 0, 16);
    ctx.queue.submit([enc.finish()]);
    let slice = back.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.expect("map the read-back"));
    dev.poll(wgpu::PollType::wait_indefinitely())
        .expect("the device");
    let v: Vec<f32> = slice
        .get_mapped_range()
        .expect("mapped range")
        .chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let ds = v[0] as f64 + v[1] as f64;
    let plain = v[2] as f64;
    let exact = 1.0 + 2e4 * (1e-7f32 as f64);
    eprintln!(
        "{}: two-f32 sum {ds:.12} (hi {}, lo {:e}), plain f32 {plain:.7}, exact {exact:.12}",
        ctx.describe(),
        v[0],
        v[1]
    );
    // the plain sum shows the test can tell: it is 1.2e-3 off
    assert!((plain - exact).abs() > 1e-4, "plain f32 sum {plain}");
    assert!(
        (ds - exact).abs() < 1e-8,
        "two-f32 sum {ds} against {exact}: the low word was lost"
    );
}

/// Each entry point binds only what it uses, read-only where its module never writes:
/// the tables the CPU uploads (the media 9, their polygons 10 and ramp edges 11) and the
/// particles' source buffer 1 are read-only wherever bound, the state words 8 (atomics)
/// never; the busiest entry point binds at most 16 storage buffers (measured 9, the
/// predictor's; the shared 22-binding layout needed 21), so the step runs on adapters that
/// offer 16 per stage, and a stage that grows past that is a change a reviewer sees here.
#[test]
fn each_entry_point_binds_only_what_it_uses() {
    let all = eisph::gpu::entry_bindings().unwrap();
    assert_eq!(all.len(), 32, "the step's entry points");
    for (stage, entry, used, read) in &all {
        for b in [1, 9, 10, 11] {
            assert!(
                !used.contains(&b) || read.contains(&b),
                "{stage}.{entry}: binding {b} is bound read_write"
            );
        }
        assert!(
            !read.contains(&8),
            "{stage}.{entry}: the state words read-only"
        );
        assert!(used.iter().all(|&b| b < 22), "{stage}.{entry}: {used:?}");
    }
    let src = eisph::gpu::stage_source("predictor").unwrap();
    assert!(
        src.contains("var<storage, read> media"),
        "the predictor's media"
    );
    assert!(
        src.contains("var<storage, read_write> work"),
        "the predictor's work"
    );
    let need = eisph::gpu::storage_buffers_needed();
    assert!((1..=16).contains(&need), "{need} storage buffers");
}
