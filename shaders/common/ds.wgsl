// hi + lo sums (the budgets of sinks.wgsl and sea.wgsl) of two f32: Knuth's two-sum, exact
// where add and subtract round correctly (Vulkan's rule). Each partial result is
// multiplied by ds_one(), a 1 that the including shader reads at run time (common/atomics.wgsl:
// the parameters): a compiler free to reassociate folds the bare form's (a + b) - a to b
// and its low word to 0. Lavapipe did: its budgets summed as plain f32
// (tests/gpu_shaders.rs two_float_sums_keep_their_low_word). Multiplying by an exact 1 changes no
// rounding, and a fused multiply-add with it rounds once, as the add alone.
fn ds_add(a: vec2<f32>, b: f32) -> vec2<f32> {
    let one = ds_one();
    let s = (a.x + b) * one;
    let bb = (s - a.x) * one;
    let e = ((a.x - (s - bb)) * one + (b - bb)) * one + a.y;
    let hi = (s + e) * one;
    return vec2<f32>(hi, (e - (hi - s)) * one);
}
