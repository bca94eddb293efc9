//! Adam (Kingma & Ba 2015) over one flat parameter buffer: one step is one
//! pass over the buffer on the CPU (a fused loop: the eight elementwise
//! libtorch ops of the textbook form each stream the whole buffer and
//! allocate three temporaries, which cost as much as a tenth of an update
//! at 256x256), and a handful of vectorized libtorch calls elsewhere.
//!
//! Moments that decay below the smallest normal `f32` are set to zero, as
//! PyTorch's `torch.set_flush_denormal(True)` would do. The moments of a
//! parameter whose gradient stays zero (a dead ReLU unit's weights) decay
//! geometrically, and in round-to-nearest they stop decaying a few units
//! above zero, as subnormal numbers, for ever. Their exact values tend to
//! zero, so zero is the closer result; and every vector instruction that
//! reads or writes a subnormal costs a microcode assist of about a hundred
//! cycles on x86, which makes the loop over a trained agent's moments
//! several times slower than over a fresh one's.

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
    /// beta2) g^2` (each set to zero below the smallest normal `f32`),
    /// `params -= lr m_hat / (sqrt(v_hat) + eps)` with the bias-corrected
    /// moments `m_hat = m / (1 - beta1^t)`, `v_hat = v / (1 - beta2^t)`.
    pub fn step(&mut self, params: &mut Tensor, grads: &Tensor) {
        match self.host_step(params, grads) {
            Some(step) => {
                for group in 0..self.groups.len() {
                    // SAFETY: one group at a time, on this thread.
                    unsafe { step.apply(group) };
                }
            }
            None => {
                self.step += 1;
                self.step_tensors(params, grads);
            }
        }
    }

    fn bias_corrections(&self) -> (f64, f64) {
        let t = self.step as i32;
        (1.0 - self.beta1.powi(t), 1.0 - self.beta2.powi(t))
    }

    /// Starts one Adam step on host memory and returns it, to be applied
    /// group by group ([`HostStep::apply`], possibly on two threads); `None`
    /// (and no step counted) unless the parameters, gradients and moments
    /// are contiguous float32 CPU buffers.
    pub fn host_step(&mut self, params: &Tensor, grads: &Tensor) -> Option<HostStep> {
        let n = params.numel();
        let on_host = [params, grads, &self.m, &self.v]
            .iter()
            .all(|t| t.device() == Device::Cpu && t.kind() == Kind::Float && t.is_contiguous());
        if !on_host {
            return None;
        }
        assert!(
            [grads, &self.m, &self.v].iter().all(|t| t.numel() == n),
            "Adam state and gradients must match the parameters"
        );
        self.step += 1;
        let (bias1, bias2) = self.bias_corrections();
        Some(HostStep {
            params: params.data_ptr() as *mut f32,
            grads: grads.data_ptr() as *const f32,
            m: self.m.data_ptr() as *mut f32,
            v: self.v.data_ptr() as *mut f32,
            groups: self.groups.clone(),
            bias1,
            w1: (1.0 - self.beta1) as f32,
            beta2: self.beta2 as f32,
            w2: (1.0 - self.beta2) as f32,
            inv_sqrt_bias2: (1.0 / bias2.sqrt()) as f32,
            eps: self.eps as f32,
        })
    }

    /// The step as vectorized libtorch ops (any device).
    fn step_tensors(&mut self, params: &mut Tensor, grads: &Tensor) {
        let (bias1, bias2) = self.bias_corrections();
        let _ = self.m.lerp_(grads, 1.0 - self.beta1);
        let _ = self.v.g_mul_scalar_(self.beta2);
        let _ = self.v.g_add_(&(grads.square() * (1.0 - self.beta2)));
        for moment in [&mut self.m, &mut self.v] {
            let subnormal = moment.abs().lt(f64::from(f32::MIN_POSITIVE));
            let _ = moment.masked_fill_(&subnormal, 0.0);
        }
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

/// One Adam step on host memory, begun by [`FlatAdam::host_step`]: raw
/// pointers into the agent's parameter, gradient and moment buffers, and
/// the step's coefficients.
pub(crate) struct HostStep {
    params: *mut f32,
    grads: *const f32,
    m: *mut f32,
    v: *mut f32,
    groups: Vec<Group>,
    bias1: f64,
    w1: f32,
    beta2: f32,
    w2: f32,
    inv_sqrt_bias2: f32,
    eps: f32,
}

// SAFETY: the pointers are into buffers the agent owns for the whole
// update; `apply` touches only one group's range, and callers apply each
// group once, from one thread.
unsafe impl Send for HostStep {}
unsafe impl Sync for HostStep {}

impl HostStep {
    /// Applies the step to group `group`: `m += (1 - beta1) (g - m)`, `v =
    /// beta2 v + (1 - beta2) g^2` (PyTorch's `lerp_` and `mul_().addcmul_()`;
    /// the second form, unlike `v += (1 - beta2) (g^2 - v)`, forms no
    /// subnormal product while `v` decays through the smallest normal
    /// numbers), each moment set to zero below the smallest normal `f32`,
    /// then `p -= lr / (1 - beta1^t) m / (sqrt(v) / sqrt(1 - beta2^t) +
    /// eps)`, one fused loop.
    ///
    /// # Safety
    /// No other thread may apply the same group at the same time, and no
    /// libtorch op may run on the four buffers meanwhile.
    pub unsafe fn apply(&self, group: usize) {
        let g = self.groups[group];
        let (start, len) = (g.start as usize, g.len as usize);
        let (p, grad, m, v) = (
            std::slice::from_raw_parts_mut(self.params.add(start), len),
            std::slice::from_raw_parts(self.grads.add(start), len),
            std::slice::from_raw_parts_mut(self.m.add(start), len),
            std::slice::from_raw_parts_mut(self.v.add(start), len),
        );
        let step_size = (g.lr / self.bias1) as f32;
        let (w1, beta2, w2) = (self.w1, self.beta2, self.w2);
        let (inv_sqrt_bias2, eps) = (self.inv_sqrt_bias2, self.eps);
        for (((p, &g), m), v) in p.iter_mut().zip(grad).zip(m).zip(v) {
            *m = flush_subnormal(*m + w1 * (g - *m));
            *v = flush_subnormal(beta2 * *v + w2 * (g * g));
            *p -= step_size * *m / (v.sqrt() * inv_sqrt_bias2 + eps);
        }
    }
}

/// `x`, or zero when `x` is subnormal (branch-free, so the loop above
/// stays vectorized).
#[inline(always)]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        x
    }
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

    /// Moments whose gradient has become zero decay to exactly zero, on
    /// both paths, instead of stopping at a subnormal value (in
    /// round-to-nearest `0.999 v` rounds back to `v` a few units above zero),
    /// and subnormal moments from an older checkpoint are cleared by the
    /// next step.
    #[test]
    fn moments_of_a_zero_gradient_decay_to_zero_not_to_subnormals() {
        let n = 64i64;
        let groups = vec![Group {
            start: 0,
            len: n,
            lr: 3e-4,
        }];
        let zero = Tensor::zeros([n], (Kind::Float, Device::Cpu));
        let subnormal = |t: &Tensor| {
            let host: Vec<f32> = Vec::try_from(t).unwrap();
            host.iter().filter(|x| x.is_subnormal()).count()
        };
        for host_loop in [true, false] {
            let mut params = Tensor::ones([n], (Kind::Float, Device::Cpu));
            let mut adam = FlatAdam::new(&params, groups.clone(), 0.9, 0.999, 1e-8);
            // Small normal moments, as a dead unit's weights have shortly
            // before their gradient became zero; the second moment needs
            // about 2,300 steps of 0.999 to pass below the normal range.
            let _ = adam.m.fill_(1e-36);
            let _ = adam.v.fill_(1e-37);
            let _ = adam.v.narrow(0, 0, 8).fill_(1e-40);
            let step = |adam: &mut FlatAdam, params: &mut Tensor| {
                if host_loop {
                    adam.step(params, &zero);
                } else {
                    adam.step += 1;
                    adam.step_tensors(params, &zero);
                }
            };
            step(&mut adam, &mut params);
            assert_eq!(
                subnormal(&adam.v),
                0,
                "a subnormal moment is cleared at once"
            );
            for _ in 0..5_000 {
                step(&mut adam, &mut params);
            }
            for (name, moment) in [("m", &adam.m), ("v", &adam.v)] {
                assert_eq!(
                    subnormal(moment),
                    0,
                    "host loop {host_loop}: {name} {moment:?}"
                );
                let largest = f64::try_from(moment.abs().max()).unwrap();
                assert_eq!(largest, 0.0, "host loop {host_loop}: {name} decays to zero");
            }
            let moved = f64::try_from((&params - 1.0).abs().max()).unwrap();
            assert!(
                moved < 1e-6,
                "parameters with no gradient hardly move ({moved})"
            );
        }
    }
}
