//! Adam (Kingma & Ba 2015) over one flat parameter buffer: a handful of
//! vectorized libtorch calls per step whatever the number of layers, instead
//! of a loop over parameter tensors.

use tch::Tensor;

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
    /// Per-element learning rate when the groups differ.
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

    /// One Adam step: `params -= lr * m_hat / (sqrt(v_hat) + eps)`.
    pub fn step(&mut self, params: &mut Tensor, grads: &Tensor) {
        self.step += 1;
        let t = self.step as i32;
        let bias1 = 1.0 - self.beta1.powi(t);
        let bias2 = 1.0 - self.beta2.powi(t);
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
