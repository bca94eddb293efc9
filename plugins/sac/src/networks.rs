//! The actor and the twin critics as plain MLPs whose weights are views into
//! one flat parameter buffer, with hand-written forward and backward passes.
//!
//! Writing the backward pass by hand (instead of libtorch autograd) is what
//! makes the update fast: it computes exactly the gradients SAC needs and no
//! others (no critic weight gradients from the actor loss, no backward pass
//! through the next-state actor forward, and through each critic only the
//! actor-loss rows where it is the smaller one), writes every activation and
//! gradient into preallocated buffers ([`Activations`]), and writes every
//! parameter gradient straight into a flat gradient buffer that one fused
//! Adam step consumes. `tests/gradients.rs` checks every gradient against
//! libtorch autograd.

use rand::Rng;
use tch::{Device, Kind, Tensor};

use waymaker::SeededRng;

/// One affine layer: `y = x w + b`. For the actor `w` is `[in, out]` and `b`
/// is `[out]`; for the twin critics `w` is `[2, in, out]` and `b` is
/// `[2, 1, out]` (critic 0 and critic 1 stacked). Both are views into a flat
/// buffer.
#[derive(Debug)]
pub(crate) struct Linear {
    pub w: Tensor,
    pub b: Tensor,
}

impl Linear {
    /// Another handle to the same weights and biases.
    pub fn shallow_clone(&self) -> Self {
        Self {
            w: self.w.shallow_clone(),
            b: self.b.shallow_clone(),
        }
    }
}

/// The layers of copy `c` (critic 0 or 1) of stacked layers from
/// [`layer_views`], as single-network views: `w` `[in, out]`, `b` `[out]`.
pub(crate) fn select(layers: &[Linear], c: i64) -> Vec<Linear> {
    layers
        .iter()
        .map(|l| Linear {
            w: l.w.get(c),
            b: l.b.get(c).view([-1]),
        })
        .collect()
}

/// Layer widths of the actor: observation, hidden..., `2 * action_dim`
/// (mean and log-std heads side by side).
pub(crate) fn actor_dims(obs_dim: usize, action_dim: usize, hidden: &[usize]) -> Vec<usize> {
    let mut d = vec![obs_dim];
    d.extend_from_slice(hidden);
    d.push(2 * action_dim);
    d
}

/// Layer widths of one critic: observation + action, hidden..., 1.
pub(crate) fn critic_dims(obs_dim: usize, action_dim: usize, hidden: &[usize]) -> Vec<usize> {
    let mut d = vec![obs_dim + action_dim];
    d.extend_from_slice(hidden);
    d.push(1);
    d
}

/// Number of parameters of an MLP with these widths, times `copies`.
pub(crate) fn mlp_numel(dims: &[usize], copies: usize) -> usize {
    copies * dims.windows(2).map(|w| w[0] * w[1] + w[1]).sum::<usize>()
}

/// Views of the layers of an MLP stored at `offset` in `flat`; `copies` is
/// 1 (actor) or 2 (stacked twin critics). Per layer the weights come first,
/// then the biases.
pub(crate) fn layer_views(
    flat: &Tensor,
    offset: usize,
    dims: &[usize],
    copies: usize,
) -> Vec<Linear> {
    let mut at = offset as i64;
    let mut take = |shape: &[i64]| {
        let n: i64 = shape.iter().product();
        let t = flat.narrow(0, at, n).view(shape);
        at += n;
        t
    };
    dims.windows(2)
        .map(|w| {
            let (i, o) = (w[0] as i64, w[1] as i64);
            if copies == 1 {
                Linear {
                    w: take(&[i, o]),
                    b: take(&[o]),
                }
            } else {
                Linear {
                    w: take(&[copies as i64, i, o]),
                    b: take(&[copies as i64, 1, o]),
                }
            }
        })
        .collect()
}

/// Appends initial values in the order of [`layer_views`]: PyTorch's
/// `nn.Linear` default, `U(-1/sqrt(fan_in), 1/sqrt(fan_in))` for weights and
/// biases, drawn from the seeded generator.
pub(crate) fn init_mlp(rng: &mut SeededRng, dims: &[usize], copies: usize, out: &mut Vec<f32>) {
    for w in dims.windows(2) {
        let bound = 1.0 / (w[0] as f32).sqrt();
        for _ in 0..copies * (w[0] * w[1] + w[1]) {
            out.push(rng.random_range(-bound..bound));
        }
    }
}

/// Preallocated activations of one network for a fixed number of rows:
/// the input of every layer (`inputs[0]` is the network input, `inputs[k]`
/// the ReLU output of hidden layer `k`) and the output. A forward pass writes
/// into these buffers, so that an update allocates no large tensor.
pub(crate) struct Activations {
    pub inputs: Vec<Tensor>,
    pub out: Tensor,
}

impl Activations {
    /// Buffers for an MLP with widths `dims` on the rows of `input`
    /// (`[rows, dims[0]]`, which the caller fills; it may be shared by
    /// several networks, e.g. the twin critics).
    pub fn new(input: &Tensor, dims: &[usize]) -> Self {
        let rows = input.size()[0];
        let options = (input.kind(), input.device());
        let mut inputs = vec![input.shallow_clone()];
        for &h in &dims[1..dims.len() - 1] {
            inputs.push(Tensor::empty([rows, h as i64], options));
        }
        let out = Tensor::empty([rows, dims[dims.len() - 1] as i64], options);
        Self { inputs, out }
    }

    /// The same buffers, rows `start..start + rows` only.
    pub fn rows(&self, start: i64, rows: i64) -> Self {
        Self {
            inputs: self
                .inputs
                .iter()
                .map(|t| t.narrow(0, start, rows))
                .collect(),
            out: self.out.narrow(0, start, rows),
        }
    }

    /// MLP forward pass of `layers` on `inputs[0]`, ReLU between layers.
    pub fn forward(&mut self, layers: &[Linear]) {
        let last = layers.len() - 1;
        for (k, l) in layers.iter().enumerate() {
            // (tch 0.27's `internal_addmm_activation` passes `use_gelu` as
            // `beta` and drops the bias, so ReLU is a separate in-place op.)
            if k < last {
                let _ = l.b.addmm_out(&self.inputs[k + 1], &self.inputs[k], &l.w);
                let _ = self.inputs[k + 1].relu_();
            } else {
                let _ = l.b.addmm_out(&self.out, &self.inputs[k], &l.w);
            }
        }
    }

    /// Keeps, of the rows from `start` on, only those at `start + rows[j]`
    /// (`rows` ascending), moved to `start + j` in every hidden layer's
    /// buffer, so that a backward pass over the first `start + rows.len()`
    /// rows skips the others. The input and output buffers are unchanged.
    pub fn keep_rows(&mut self, start: i64, rows: &Tensor) {
        let n = rows.size()[0];
        for h in &mut self.inputs[1..] {
            let tail = h.narrow(0, start, h.size()[0] - start);
            let kept = tail.index_select(0, rows);
            h.narrow(0, start, n).copy_(&kept);
        }
    }
}

/// The output of `layers` for `x` `[n, dims[0]]` in freshly allocated
/// buffers (acting, diagnostics).
pub(crate) fn forward(layers: &[Linear], x: &Tensor) -> Tensor {
    let mut dims: Vec<usize> = layers.iter().map(|l| l.w.size()[0] as usize).collect();
    dims.push(layers[layers.len() - 1].w.size()[1] as usize);
    let mut acts = Activations::new(x, &dims);
    acts.forward(layers);
    acts.out
}

/// One `[rows, width]` buffer per hidden layer of an MLP with widths `dims`,
/// for the gradients that [`backward`] propagates.
pub(crate) fn backward_buffers(dims: &[usize], rows: i64, device: Device) -> Vec<Tensor> {
    dims[1..dims.len() - 1]
        .iter()
        .map(|&h| Tensor::empty([rows, h as i64], (Kind::Float, device)))
        .collect()
}

/// Backpropagates `d_out`, the gradient with respect to the output of the
/// first `rows` rows of the forward pass `acts`, through `layers`: writes
/// the weight and bias gradients of the first `weight_rows` of those rows
/// into `grads` and returns the gradient with respect to the first layer's
/// pre-activation, `[rows, dims[1]]` (a view of `buffers[0]`, see
/// [`backward_buffers`]); the gradient with respect to the network input is
/// left to the caller, who needs at most a few of its columns.
pub(crate) fn backward(
    layers: &[Linear],
    grads: &[Linear],
    acts: &Activations,
    d_out: &Tensor,
    buffers: &[Tensor],
    rows: i64,
    weight_rows: i64,
) -> Tensor {
    let mut dz = d_out.shallow_clone();
    for k in (0..layers.len()).rev() {
        weight_gradient(&grads[k], &acts.inputs[k], &dz, weight_rows);
        if k > 0 {
            dz = input_gradient(&layers[k], &acts.inputs[k], &dz, &buffers[k - 1], rows);
        }
    }
    dz
}

/// The weight and bias gradients of one layer, from its input `x` and the
/// gradient `dz` with respect to its output, over the first `weight_rows`
/// rows, written into `grad`.
pub(crate) fn weight_gradient(grad: &Linear, x: &Tensor, dz: &Tensor, weight_rows: i64) {
    let dz_weight_rows = dz.narrow(0, 0, weight_rows);
    let _ = x
        .narrow(0, 0, weight_rows)
        .tr()
        .mm_out(&grad.w, &dz_weight_rows);
    let _ = dz_weight_rows.sum_intlist_out(&grad.b, [0i64].as_slice(), false, Kind::Float);
}

/// The gradient with respect to the pre-activation of the layer below:
/// `dz` (first `rows` rows, with respect to this layer's output) through
/// this layer's weights and through the ReLU that produced its input `x`,
/// written into `buffer` and returned as a view of it.
pub(crate) fn input_gradient(
    layer: &Linear,
    x: &Tensor,
    dz: &Tensor,
    buffer: &Tensor,
    rows: i64,
) -> Tensor {
    let next = buffer.narrow(0, 0, rows);
    let _ = dz.mm_out(&next, &layer.w.tr());
    let _ = x
        .narrow(0, 0, rows)
        .threshold_backward_grad_input(&next, &next, 0.0);
    next
}

/// Multiply-add FLOPs (2 per MAC) of one forward pass over `rows` rows.
pub(crate) fn forward_flops(dims: &[usize], copies: usize, rows: usize) -> f64 {
    2.0 * (copies * rows) as f64 * dims.windows(2).map(|w| (w[0] * w[1]) as f64).sum::<f64>()
}

/// Matmul FLOPs (2 per multiply-add) of one update of [`crate::Sac`] with
/// these dimensions (the same `hidden` widths for the actor and the
/// critics) and minibatch size `B = batch`, and of a
/// Stable-Baselines3-style update for comparison: `(this, sb3)`.
///
/// This implementation runs the actor forward on `2B` rows (`s` and `s'`),
/// the target critics on `B`, the twin critics on `2B` (`(s, a)` and
/// `(s, a~)`), critic weight gradients on `B` rows and input gradients on
/// `B` rows per critic plus `B` rows in all for the actor loss (each
/// `(s, a~)` row goes back through its smaller critic only), actor weight
/// and input gradients on `B`. The SB3-style update runs the same forwards
/// and full weight and input gradients through both critics for the actor
/// loss too.
///
/// ```
/// // Obs 20, action 4, 256x256, batch 256: about 0.66 GFLOP for SB3.
/// let (ours, sb3) = waymaker_sac::flops_per_update(20, 4, &[256, 256], 256);
/// assert!((sb3 / 1e9 - 0.66).abs() < 0.01 && ours < 0.9 * sb3);
/// ```
pub fn flops_per_update(
    obs_dim: usize,
    action_dim: usize,
    hidden: &[usize],
    batch: usize,
) -> (f64, f64) {
    let a = actor_dims(obs_dim, action_dim, hidden);
    let c = critic_dims(obs_dim, action_dim, hidden);
    let actor = forward_flops(&a, 1, batch);
    let critics = forward_flops(&c, 2, batch);
    // Input gradient of a layer stack, skipping the first layer's (not needed).
    let input_grad = |dims: &[usize], copies: usize| forward_flops(&dims[1..], copies, batch);
    let ours = 2.0 * actor // forward s, s'
        + critics // target
        + 2.0 * critics // (s, a) and (s, a~)
        + critics // critic weight gradients
        + input_grad(&c, 2) // critic input gradients, (s, a) rows
        + input_grad(&c, 1) // and (s, a~) rows, through the smaller critic
        + 2.0 * batch as f64 * (action_dim * c[1]) as f64 // d a~ through layer 1
        + actor // actor weight gradients
        + input_grad(&a, 1); // actor input gradients
                             // SB3: the same forwards, full weight and input gradients through the
                             // critics for the actor loss too.
    let sb3 = 3.0 * actor + 6.0 * critics + input_grad(&c, 2) + input_grad(&a, 1);
    (ours, sb3)
}
