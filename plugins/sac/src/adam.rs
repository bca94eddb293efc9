//! Adam (Kingma & Ba 2015) over one flat parameter buffer: one step is one
//! pass over the buffer on the CPU (a fused loop: the eight elementwise
//! libtorch ops of the textbook form each stream the whole buffer and
//! allocate three temporaries, which cost as much as a tenth of an update
//! at 256x256), and a handful of vectorized libtorch calls elsewhere.

use tch::{Device, Kind, Tensor};

/// A contiguous range of the flat buffer with its own learning rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Group {
    pub start: i64,
    pub len: i64,
    pub lr: f64,
}

/// Adam's state for a flat buffer; identical to PyTorch's `Adam` (no weight
/// decay, no AMSGrad) with one parameter group per [`Group`].
#[derive(Debug)]
pub(crate) struct FlatAdam {
    pub m: Tensor,
    pub v: Tensor,
    pub step: u64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    groups: Vec<Group>,
    /// Per-element learning rate when the groups differ (libtorch ops).
    lr_per_element: Option<Tensor>,
}

impl FlatAdam {
    pub fn new(params: &Tensor, groups: Vec<Group>, beta1: f64, beta2: f64, eps: f64) -> Self {
        let m = params.zeros_like();
        let v = params.zeros_like();
        let same = groups.windows(2).all(|w| w[0].lr == w[1].lr);
        let lr_per_element = (!same).then(|| {
            let lr = params.zeros_like();
            for g in &groups {
                let _ = lr.narrow(0, g.start, g.len).fill_(g.lr);
            }
            lr
        });
        Self {
            m,
            v,
            step: 0,
            beta1,
            beta2,
            eps,
            groups,
            lr_per_element,
        }
    }

    /// One Adam step: `m = beta1 m + (1 - beta1) g`, `v = beta2 v + (1 -
    /// beta2) g^2`, `params -= lr m_hat / (sqrt(v_hat) + eps)` with the
    /// bias-corrected moments `m_hat = m / (1 - beta1^t)`, `v_hat = v / (1 -
    /// beta2^t)`.
    pub fn step(&mut self, params: &mut Tensor, grads: &Tensor) {
        self.step += 1;
        let on_host = [&*params, grads, &self.m, &self.v]
            .iter()
            .all(|t| t.device() == Device::Cpu && t.kind() == Kind::Float && t.is_contiguous());
        if on_host {
            self.step_host(params, grads);
        } else {
            self.step_tensors(params, grads);
        }
    }

    fn bias_corrections(&self) -> (f64, f64) {
        let t = self.step as i32;
        (1.0 - self.beta1.powi(t), 1.0 - self.beta2.powi(t))
    }

    /// The step as one fused loop over host memory.
    fn step_host(&mut self, params: &Tensor, grads: &Tensor) {
        let (bias1, bias2) = self.bias_corrections();
        let n = params.numel();
        assert!(
            [grads, &self.m, &self.v].iter().all(|t| t.numel() == n),
            "Adam state and gradients must match the parameters"
        );
        // SAFETY: the four tensors are distinct contiguous float32 CPU
        // buffers of `n` elements (checked above and by the caller), owned
        // by the agent; no libtorch op runs on them while these slices live.
        let (p, g, m, v) = unsafe {
            (
                host_slice(params, n),
                &*host_slice(grads, n),
                host_slice(&self.m, n),
                host_slice(&self.v, n),
            )
        };
        let (w1, w2) = ((1.0 - self.beta1) as f32, (1.0 - self.beta2) as f32);
        let inv_sqrt_bias2 = (1.0 / bias2.sqrt()) as f32;
        let eps = self.eps as f32;
        for group in &self.groups {
            let range = group.start as usize..(group.start + group.len) as usize;
            let step_size = (group.lr / bias1) as f32;
            let lanes = p[range.clone()]
                .iter_mut()
                .zip(&g[range.clone()])
                .zip(&mut m[range.clone()])
                .zip(&mut v[range]);
            for (((p, &g), m), v) in lanes {
                *m += w1 * (g - *m);
                *v += w2 * (g * g - *v);
                *p -= step_size * *m / (v.sqrt() * inv_sqrt_bias2 + eps);
            }
        }
    }

    /// The step as vectorized libtorch ops (any device).
    fn step_tensors(&mut self, params: &mut Tensor, grads: &Tensor) {
        let (bias1, bias2) = self.bias_corrections();
        let _ = self.m.lerp_(grads, 1.0 - self.beta1);
        let _ = self.v.lerp_(&grads.square(), 1.0 - self.beta2);
        let mut denom = self.v.sqrt();
        let _ = denom.g_div_scalar_(bias2.sqrt());
        let _ = denom.g_add_scalar_(self.eps);
        let mut update = &self.m / &denom;
        match &self.lr_per_element {
            Some(lr) => {
                let _ = update.g_mul_(lr);
                let _ = update.g_mul_scalar_(1.0 / bias1);
            }
            None => {
                let _ = update.g_mul_scalar_(self.groups[0].lr / bias1);
            }
        }
        let _ = params.g_sub_(&update);
    }
}

/// The `n` elements of a contiguous float32 CPU tensor.
///
/// # Safety
/// `t` must be a contiguous float32 CPU tensor of `n` elements, and nothing
/// else may read or write its memory while the slice lives.
#[allow(clippy::mut_from_ref)]
unsafe fn host_slice(t: &Tensor, n: usize) -> &mut [f32] {
    std::slice::from_raw_parts_mut(t.data_ptr() as *mut f32, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fused host loop and the libtorch ops take the same steps.
    #[test]
    fn host_loop_matches_tensor_ops() {
        let n = 1000i64;
        let params = Tensor::randn([n], (Kind::Float, Device::Cpu));
        let groups = vec![
            Group {
                start: 0,
                len: 600,
                lr: 1e-3,
            },
            Group {
                start: 600,
                len: 399,
                lr: 3e-4,
            },
            Group {
                start: 999,
                len: 1,
                lr: 0.05,
            },
        ];
        let mut host = FlatAdam::new(&params, groups.clone(), 0.9, 0.999, 1e-8);
        let mut ops = FlatAdam::new(&params, groups, 0.9, 0.999, 1e-8);
        let (mut a, mut b) = (params.copy(), params.copy());
        for k in 0..20 {
            let grads = Tensor::randn([n], (Kind::Float, Device::Cpu)) * (1.0 + k as f64);
            host.step(&mut a, &grads);
            ops.step += 1;
            ops.step_tensors(&mut b, &grads);
        }
        assert_eq!(host.step, 20);
        let moved = f64::try_from((&a - &params).abs().max()).unwrap();
        assert!(moved > 1e-3, "the parameters move ({moved})");
        for (x, y) in [(&a, &b), (&host.m, &ops.m), (&host.v, &ops.v)] {
            let diff = f64::try_from((x - y).abs().max()).unwrap();
            let scale = f64::try_from(y.abs().max()).unwrap();
            assert!(diff <= 1e-6 * scale, "host {x:?} vs ops {y:?}: {diff}");
        }
    }
}
