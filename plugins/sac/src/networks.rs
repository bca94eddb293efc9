//! The actor and the twin critics as plain MLPs whose weights are views into
//! one flat parameter buffer, with hand-written forward and backward passes.
//!
//! Writing the backward pass by hand (instead of libtorch autograd) is what
//! makes the update fast: it computes exactly the gradients SAC needs and no
//! others (no critic weight gradients from the actor loss, no backward pass
//! through the next-state actor forward), runs the twin critics as one
//! batched matmul per layer, and writes every gradient straight into a flat
//! gradient buffer that one fused Adam step consumes. `tests/gradients.rs`
//! checks every gradient against libtorch autograd.

use rand::Rng;
use tch::{Kind, Tensor};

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

/// Activations kept by a forward pass for the backward pass: the input of
/// every layer (`inputs[0]` is the network input, `inputs[k]` the ReLU output
/// of hidden layer `k`) and the output.
pub(crate) struct Cache {
    pub inputs: Vec<Tensor>,
    pub out: Tensor,
}

/// Actor MLP forward for `x` `[n, obs]`; returns `[n, 2 * action_dim]`.
pub(crate) fn actor_forward(layers: &[Linear], x: &Tensor) -> Cache {
    let mut inputs = Vec::with_capacity(layers.len());
    let mut h = x.shallow_clone();
    let last = layers.len() - 1;
    for (k, l) in layers.iter().enumerate() {
        let next = if k < last {
            // (tch 0.27's `internal_addmm_activation` passes `use_gelu` as
            // `beta` and drops the bias, so it cannot be used here.)
            let mut z = l.b.addmm(&h, &l.w);
            let _ = z.relu_();
            z
        } else {
            l.b.addmm(&h, &l.w)
        };
        inputs.push(h);
        h = next;
    }
    Cache { inputs, out: h }
}

/// Twin-critic forward for `x` `[n, obs + action]`; `out` is `[2, n, 1]`
/// (critic 0 and critic 1).
pub(crate) fn critic_forward(layers: &[Linear], x: &Tensor) -> Cache {
    let n = x.size()[0];
    let mut inputs = Vec::with_capacity(layers.len());
    let mut h = x
        .unsqueeze(0)
        .expand([2, n, x.size()[1]], false)
        .contiguous();
    let last = layers.len() - 1;
    for (k, l) in layers.iter().enumerate() {
        let mut next = l.b.baddbmm(&h, &l.w, 1.0, 1.0);
        if k < last {
            let _ = next.relu_();
        }
        inputs.push(h);
        h = next;
    }
    Cache { inputs, out: h }
}

/// Actor backward for the first `rows` rows of a forward pass: writes the
/// weight and bias gradients of `dout` (`[rows, 2 * action_dim]`) into
/// `grads`.
pub(crate) fn actor_backward(
    layers: &[Linear],
    grads: &[Linear],
    cache: &Cache,
    dout: &Tensor,
    rows: i64,
) {
    let mut dz = dout.shallow_clone();
    for k in (0..layers.len()).rev() {
        let x = cache.inputs[k].narrow(0, 0, rows);
        let _ = x.tr().mm_out(&grads[k].w, &dz);
        let _ = dz.sum_intlist_out(&grads[k].b, [0i64].as_slice(), false, Kind::Float);
        if k > 0 {
            let dx = dz.mm(&layers[k].w.tr());
            dz = x.threshold_backward(&dx, 0.0);
        }
    }
}

/// Twin-critic backward for a forward pass over `2 * rows` rows: the first
/// `rows` rows are replay-buffer pairs `(s, a)` (their critic loss gives
/// weight gradients, written into `grads`), the last `rows` rows are
/// `(s, a~pi)` (the actor loss: only the gradient with respect to the action
/// columns is needed, and returned summed over both critics, `[rows,
/// action_dim]`). `dq` is `[2, 2 rows, 1]`.
pub(crate) fn critic_backward(
    layers: &[Linear],
    grads: &[Linear],
    cache: &Cache,
    dq: &Tensor,
    rows: i64,
    obs_dim: i64,
    action_dim: i64,
) -> Tensor {
    let mut dz = dq.shallow_clone();
    for k in (0..layers.len()).rev() {
        let x = &cache.inputs[k];
        let dz_data = dz.narrow(1, 0, rows);
        let _ = x
            .narrow(1, 0, rows)
            .transpose(1, 2)
            .bmm_out(&grads[k].w, &dz_data);
        let _ = dz_data.sum_intlist_out(&grads[k].b, [1i64].as_slice(), true, Kind::Float);
        if k > 0 {
            let dx = dz.bmm(&layers[k].w.transpose(1, 2));
            dz = x.threshold_backward(&dx, 0.0);
        }
    }
    let w_action = layers[0].w.narrow(1, obs_dim, action_dim);
    dz.narrow(1, rows, rows)
        .bmm(&w_action.transpose(1, 2))
        .sum_dim_intlist([0i64].as_slice(), false, Kind::Float)
}

/// Multiply-add FLOPs (2 per MAC) of one forward pass over `rows` rows.
pub(crate) fn forward_flops(dims: &[usize], copies: usize, rows: usize) -> f64 {
    2.0 * (copies * rows) as f64 * dims.windows(2).map(|w| (w[0] * w[1]) as f64).sum::<f64>()
}
