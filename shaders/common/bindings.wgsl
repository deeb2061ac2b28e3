// The step's bindings. Each stage's module declares a binding `read` where none of its
// functions writes it (src/gpu/pipelines.rs rewrites the access), and its pipelines
// bind only the bindings their entry point uses.

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read_write> src: array<Particle>;
@group(0) @binding(2) var<storage, read_write> dst: array<Particle>;
@group(0) @binding(3) var<storage, read_write> work: array<Work>;
@group(0) @binding(4) var<storage, read_write> p_next: array<f32>;
@group(0) @binding(5) var<storage, read_write> cell_count: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> cell_start: array<u32>;
@group(0) @binding(7) var<storage, read_write> keyrank: array<vec2<u32>>;
@group(0) @binding(8) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read_write> media: array<Medium>;
@group(0) @binding(10) var<storage, read_write> verts: array<vec2<f32>>;
@group(0) @binding(11) var<storage, read_write> ramp_edges: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> zones: array<Zone>;
@group(0) @binding(13) var<storage, read_write> deletions: array<Deletion>;
@group(0) @binding(14) var<storage, read_write> args: array<u32>;
// neighbour candidates per particle: j | image code << 28, NB slots each
@group(0) @binding(15) var<storage, read_write> nbr: array<u32>;
@group(0) @binding(16) var<storage, read_write> nbr_count: array<u32>;
// the Laplacian coefficient a_ij = -A_ij of each neighbour slot (divergence), and the
// pressure the Jacobi sweeps read
@group(0) @binding(17) var<storage, read_write> coef: array<f32>;
@group(0) @binding(18) var<storage, read_write> p_cur: array<f32>;
// per particle (D_11, D_22, a, b) of the salinity transport
@group(0) @binding(19) var<storage, read_write> disp: array<vec4<f32>>;
@group(0) @binding(20) var<storage, read_write> sinks: array<Sink>;
@group(0) @binding(21) var<storage, read_write> sea: SeaBuf;
