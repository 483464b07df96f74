//! A small multilayer perceptron: dense layers, ReLU hidden activations, a linear output, He
//! initialisation, batched forward and backward passes — the Q-networks of §4.2 (3→24→48→27) and
//! Fig. 6.1 (7→128→256→2187).
//!
//! Layout. All parameters live in one flat vector (layer by layer: the weights W_l, row-major
//! out × in, then the biases b_l), so optimisers, gradient clipping and the target network's soft
//! update work on plain slices. A batch is row-major, one sample per row. The forward pass of layer
//! l is Z_l = A_{l−1} W_lᵀ + 1 b_lᵀ, A_l = ReLU(Z_l) (identity on the last layer); the backward pass
//! gives ∂L/∂W_l = ∂L/∂Z_lᵀ A_{l−1}, ∂L/∂b_l = Σ_rows ∂L/∂Z_l and ∂L/∂A_{l−1} = ∂L/∂Z_l W_l. All three
//! products are strided GEMMs (matrixmultiply), so no transpose is ever copied; a single row (the
//! agent choosing an action) is a dot product per output instead, reading each weight row in place.
//!
//! The network owns no scratch: [`Workspace`] holds the activations of one batch size and is
//! reused, so the training loop allocates no buffers of its own after its first step (matrixmultiply
//! still allocates a packing buffer inside each GEMM call).

use crate::learn::LearnError;
use crate::rng::SplitMix64;

/// A dense ReLU network with a linear output layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    /// Offsets of (W_l, b_l) in `params`.
    offsets: Vec<(usize, usize)>,
    params: Vec<f64>,
}

/// Activations (and their gradients) of one batch, reused across calls.
#[derive(Clone, Debug)]
pub struct Workspace {
    batch: usize,
    /// `acts[0]` is the input batch, `acts[l]` the output of layer l (post-ReLU except the last).
    acts: Vec<Vec<f64>>,
    /// ∂L/∂Z_l scratch per layer, and ∂L/∂A for the layer below.
    delta: Vec<Vec<f64>>,
}

impl Workspace {
    /// The batch size this workspace holds.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// The input rows (batch × input), to be filled before [`Mlp::forward`].
    pub fn input_mut(&mut self) -> &mut [f64] {
        &mut self.acts[0]
    }

    /// The network output of the last forward pass (batch × output, row-major).
    pub fn output(&self) -> &[f64] {
        self.acts.last().map(|v| v.as_slice()).unwrap_or(&[])
    }

    /// ∂L/∂output, to be filled before [`Mlp::backward`] (batch × output).
    pub fn output_grad_mut(&mut self) -> &mut [f64] {
        let n = self.delta.len();
        &mut self.delta[n - 1]
    }
}

/// A matrix operand of [`gemm`]: its entries and (row stride, column stride).
struct Strided<T> {
    data: T,
    strides: (usize, usize),
}

fn op(data: &[f64], strides: (usize, usize)) -> Strided<&[f64]> {
    Strided { data, strides }
}

/// C (m×n) = α A B + β C, (m, k, n) = `dims`, with arbitrary strides for each operand.
fn gemm(
    (m, k, n): (usize, usize, usize),
    alpha: f64,
    a: Strided<&[f64]>,
    b: Strided<&[f64]>,
    beta: f64,
    c: Strided<&mut [f64]>,
) {
    let (Strided { data: a, strides: (rsa, csa) }, Strided { data: b, strides: (rsb, csb) }) = (a, b);
    let Strided { data: c, strides: (rsc, csc) } = c;
    if m == 0 || n == 0 {
        return;
    }
    // Every element addressed must be inside its slice: the bounds that make the call sound.
    let last = |rows: usize, cols: usize, rs: usize, cs: usize| (rows - 1) * rs + (cols - 1) * cs;
    assert!(k == 0 || last(m, k, rsa, csa) < a.len(), "gemm: A out of bounds");
    assert!(k == 0 || last(k, n, rsb, csb) < b.len(), "gemm: B out of bounds");
    assert!(last(m, n, rsc, csc) < c.len(), "gemm: C out of bounds");
    // SAFETY: the asserts above keep every index matrixmultiply touches inside the three slices,
    // C does not alias A or B (it is a distinct &mut), and the strides fit in isize.
    unsafe {
        matrixmultiply::dgemm(
            m,
            k,
            n,
            alpha,
            a.as_ptr(),
            rsa as isize,
            csa as isize,
            b.as_ptr(),
            rsb as isize,
            csb as isize,
            beta,
            c.as_mut_ptr(),
            rsc as isize,
            csc as isize,
        );
    }
}

/// x · y with four independent accumulators (so the sum is not one serial dependency chain).
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail: f64 = xc.remainder().iter().zip(yc.remainder()).map(|(a, b)| a * b).sum();
    for (a, b) in xc.zip(yc) {
        for k in 0..4 {
            acc[k] += a[k] * b[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

impl Mlp {
    /// A network with layer widths `sizes` (input, hidden…, output), weights drawn from the He
    /// normal distribution N(0, 2/fan_in) (suited to ReLU) and zero biases.
    pub fn new(sizes: &[usize], rng: &mut SplitMix64) -> Result<Mlp, LearnError> {
        if sizes.len() < 2 {
            return Err(LearnError::Config(format!(
                "a network needs at least an input and an output layer, got {} layer sizes",
                sizes.len()
            )));
        }
        if let Some(i) = sizes.iter().position(|&s| s == 0) {
            return Err(LearnError::Config(format!("layer {i} has width 0")));
        }
        let mut offsets = Vec::with_capacity(sizes.len() - 1);
        let mut total = 0usize;
        for w in sizes.windows(2) {
            let nw = w[0].checked_mul(w[1]).ok_or_else(|| LearnError::Config("network too large".into()))?;
            offsets.push((total, total + nw));
            total = total
                .checked_add(nw + w[1])
                .filter(|&t| t <= 1 << 28)
                .ok_or_else(|| LearnError::Config("network too large (over 2^28 parameters)".into()))?;
        }
        let mut params = vec![0.0; total];
        for (l, w) in sizes.windows(2).enumerate() {
            let std = (2.0 / w[0] as f64).sqrt();
            let (ow, ob) = offsets[l];
            for p in &mut params[ow..ob] {
                *p = std * rng.normal();
            }
        }
        Ok(Mlp { sizes: sizes.to_vec(), offsets, params })
    }

    /// Layer widths (input, hidden…, output).
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        *self.sizes.last().expect("at least two layers")
    }

    /// Number of weights and biases.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// All parameters, flat (layer by layer: W_l row-major out × in, then b_l).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// Mutable parameters, same layout as [`Mlp::params`].
    pub fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// The (start, end) ranges of each layer's weights and biases in the flat parameter vector:
    /// `[(w_start, b_start, b_end)]`, the unit that per-tensor gradient clipping works on.
    pub fn tensors(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        self.offsets.iter().zip(self.sizes.windows(2)).flat_map(|(&(ow, ob), w)| [ow..ob, ob..ob + w[1]])
    }

    /// A workspace for batches of `batch` rows.
    pub fn workspace(&self, batch: usize) -> Workspace {
        Workspace {
            batch,
            acts: self.sizes.iter().map(|&s| vec![0.0; s * batch]).collect(),
            delta: self.sizes.iter().map(|&s| vec![0.0; s * batch]).collect(),
        }
    }

    /// Forward pass of the batch in `ws.input_mut()`; the result is `ws.output()`.
    pub fn forward(&self, ws: &mut Workspace) {
        self.forward_until(ws, self.sizes.len() - 1);
    }

    /// Layers 0..layers of the forward pass.
    fn forward_until(&self, ws: &mut Workspace, layers: usize) {
        assert_eq!(ws.acts.len(), self.sizes.len(), "workspace made for another network");
        let b = ws.batch;
        let nl = self.sizes.len() - 1;
        for l in 0..layers {
            let (ni, no) = (self.sizes[l], self.sizes[l + 1]);
            let (ow, ob) = self.offsets[l];
            let (lo, hi) = ws.acts.split_at_mut(l + 1);
            let a_in = &lo[l];
            let z = &mut hi[0];
            let bias = &self.params[ob..ob + no];
            let w = &self.params[ow..ob];
            if b == 1 {
                // One row (acting): z_j = b_j + W_j · a, reading each weight row once in place (a GEMM
                // would pack the whole W into a buffer first).
                for (j, (zj, wj)) in z.iter_mut().zip(w.chunks_exact(ni)).enumerate() {
                    *zj = bias[j] + dot(wj, a_in);
                }
            } else {
                // Z = 1 bᵀ, then Z += A Wᵀ.
                for row in z.chunks_exact_mut(no) {
                    row.copy_from_slice(bias);
                }
                gemm((b, ni, no), 1.0, op(a_in, (ni, 1)), op(w, (1, ni)), 1.0, Strided { data: z, strides: (no, 1) });
            }
            if l + 1 < nl {
                for v in z.iter_mut() {
                    *v = v.max(0.0);
                }
            }
        }
    }

    /// Forward pass of one input; writes the output into `out`. Uses `ws` (batch 1).
    pub fn predict(&self, x: &[f64], ws: &mut Workspace, out: &mut [f64]) {
        assert_eq!(ws.batch, 1, "predict needs a batch-1 workspace");
        ws.acts[0].copy_from_slice(x);
        self.forward(ws);
        out.copy_from_slice(ws.output());
    }

    /// Backward pass after [`Mlp::forward`] on the same workspace, with ∂L/∂output already in
    /// `ws.output_grad_mut()`. Writes ∂L/∂params into `grad` (overwritten, same layout as params).
    pub fn backward(&self, ws: &mut Workspace, grad: &mut [f64]) {
        assert_eq!(grad.len(), self.params.len(), "gradient buffer of the wrong length");
        let nl = self.sizes.len() - 1;
        self.backward_layers(ws, grad, nl);
    }

    /// Layers `top − 1` down to 0, with ∂L/∂A_top in `ws.delta[top]` (masked by ReLU′ unless it is
    /// the network output).
    fn backward_layers(&self, ws: &mut Workspace, grad: &mut [f64], top: usize) {
        let b = ws.batch;
        let nl = self.sizes.len() - 1;
        for l in (0..top).rev() {
            let (ni, no) = (self.sizes[l], self.sizes[l + 1]);
            let (ow, ob) = self.offsets[l];
            if l + 1 < nl {
                // ∂L/∂Z_l = ∂L/∂A_l ⊙ ReLU′(Z_l); A_l > 0 exactly where Z_l > 0.
                let dz = &mut ws.delta[l + 1];
                for (d, &a) in dz.iter_mut().zip(&ws.acts[l + 1]) {
                    if a <= 0.0 {
                        *d = 0.0;
                    }
                }
            }
            let dz = &ws.delta[l + 1];
            let a_in = &ws.acts[l];
            // ∂L/∂W_l (no × ni) = dZᵀ A.
            let (gw, gb) = grad[ow..ob + no].split_at_mut(ob - ow);
            gemm((no, b, ni), 1.0, op(dz, (1, no)), op(a_in, (ni, 1)), 0.0, Strided { data: gw, strides: (ni, 1) });
            gb.fill(0.0);
            for row in dz.chunks_exact(no) {
                for (g, d) in gb.iter_mut().zip(row) {
                    *g += d;
                }
            }
            if l > 0 {
                // ∂L/∂A_{l−1} (b × ni) = dZ W.
                let (lo, hi) = ws.delta.split_at_mut(l + 1);
                gemm(
                    (b, no, ni),
                    1.0,
                    op(&hi[0], (no, 1)),
                    op(&self.params[ow..ob], (ni, 1)),
                    0.0,
                    Strided { data: &mut lo[l], strides: (ni, 1) },
                );
            }
        }
    }

    /// Forward pass of the hidden layers only (everything but the output layer), for
    /// [`Mlp::output_at`] and [`Mlp::backward_sparse`].
    pub fn forward_hidden(&self, ws: &mut Workspace) {
        self.forward_until(ws, self.sizes.len() - 2);
    }

    /// Output j of batch row `row` after [`Mlp::forward_hidden`]: b_j + W_j · A_row.
    pub fn output_at(&self, ws: &Workspace, row: usize, j: usize) -> f64 {
        let nl = self.sizes.len() - 1;
        let ni = self.sizes[nl - 1];
        let (ow, ob) = self.offsets[nl - 1];
        let w = &self.params[ow + j * ni..ow + (j + 1) * ni];
        let a = &ws.acts[nl - 1][row * ni..(row + 1) * ni];
        self.params[ob + j] + w.iter().zip(a).map(|(x, y)| x * y).sum::<f64>()
    }

    /// Backward pass after [`Mlp::forward_hidden`] when ∂L/∂output is nonzero only at one output
    /// per row: `picks[row] = (j, ∂L/∂y_{row, j})`. This is the DQN case (the TD loss touches only
    /// the taken action), and costs O(batch · width) in the output layer instead of
    /// O(batch · width · outputs). Writes ∂L/∂params into `grad` (overwritten).
    pub fn backward_sparse(&self, ws: &mut Workspace, picks: &[(usize, f64)], grad: &mut [f64]) {
        assert_eq!(grad.len(), self.params.len(), "gradient buffer of the wrong length");
        assert_eq!(picks.len(), ws.batch, "one pick per batch row");
        let nl = self.sizes.len() - 1;
        let (ni, no) = (self.sizes[nl - 1], self.sizes[nl]);
        let (ow, ob) = self.offsets[nl - 1];
        grad[ow..ob + no].fill(0.0);
        let a_in = &ws.acts[nl - 1];
        for (row, &(j, g)) in picks.iter().enumerate() {
            assert!(j < no, "pick {j} out of {no} outputs");
            let a = &a_in[row * ni..(row + 1) * ni];
            for (gw, x) in grad[ow + j * ni..ow + (j + 1) * ni].iter_mut().zip(a) {
                *gw += g * x;
            }
            grad[ob + j] += g;
        }
        if nl > 1 {
            let (lo, _) = ws.delta.split_at_mut(nl);
            let da = &mut lo[nl - 1];
            for (row, &(j, g)) in picks.iter().enumerate() {
                let w = &self.params[ow + j * ni..ow + (j + 1) * ni];
                for (d, x) in da[row * ni..(row + 1) * ni].iter_mut().zip(w) {
                    *d = g * x;
                }
            }
            self.backward_layers(ws, grad, nl - 1);
        }
    }
}

/// First-order optimiser of a flat parameter vector. Serde: `{"kind": "sgd"}`,
/// `{"kind": "adam", "beta1": 0.9, "beta2": 0.999, "eps": 1e-8}`, `{"kind": "rms-prop", …}`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Optimizer {
    /// Plain gradient descent.
    Sgd,
    /// Adam (Kingma & Ba 2015) with moment decays β1, β2 and denominator offset ε.
    Adam { beta1: f64, beta2: f64, eps: f64 },
    /// RMSProp with squared-gradient decay ρ and offset ε.
    RmsProp { rho: f64, eps: f64 },
}

impl Optimizer {
    /// Adam with β1 = 0.9, β2 = 0.999, ε = 1e-8 (the values MATLAB's toolbox uses too).
    pub const ADAM: Optimizer = Optimizer::Adam { beta1: 0.9, beta2: 0.999, eps: 1e-8 };
    /// RMSProp with ρ = 0.9, ε = 1e-8.
    pub const RMSPROP: Optimizer = Optimizer::RmsProp { rho: 0.9, eps: 1e-8 };

    pub(crate) fn validate(&self) -> Result<(), LearnError> {
        let ok = |x: f64| x.is_finite() && (0.0..1.0).contains(&x);
        match *self {
            Optimizer::Sgd => Ok(()),
            Optimizer::Adam { beta1, beta2, eps } if ok(beta1) && ok(beta2) && eps > 0.0 => Ok(()),
            Optimizer::RmsProp { rho, eps } if ok(rho) && eps > 0.0 => Ok(()),
            o => Err(LearnError::Config(format!("optimizer {o:?}: decays must be in [0, 1) and eps > 0"))),
        }
    }
}

/// Optimiser state (moments) for one parameter vector.
#[derive(Clone, Debug)]
pub struct OptimizerState {
    kind: Optimizer,
    m: Vec<f64>,
    v: Vec<f64>,
    t: u64,
}

impl OptimizerState {
    /// Zeroed state for `n` parameters.
    pub fn new(kind: Optimizer, n: usize) -> Self {
        let (m, v) = match kind {
            Optimizer::Sgd => (Vec::new(), Vec::new()),
            Optimizer::Adam { .. } => (vec![0.0; n], vec![0.0; n]),
            Optimizer::RmsProp { .. } => (Vec::new(), vec![0.0; n]),
        };
        OptimizerState { kind, m, v, t: 0 }
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// One descent step θ ← θ − lr·(update from grad).
    pub fn step(&mut self, params: &mut [f64], grad: &[f64], lr: f64) {
        assert_eq!(params.len(), grad.len());
        self.t += 1;
        match self.kind {
            Optimizer::Sgd => {
                for (p, g) in params.iter_mut().zip(grad) {
                    *p -= lr * g;
                }
            }
            Optimizer::Adam { beta1, beta2, eps } => {
                let c1 = 1.0 - beta1.powi(self.t.min(i32::MAX as u64) as i32);
                let c2 = 1.0 - beta2.powi(self.t.min(i32::MAX as u64) as i32);
                for i in 0..params.len() {
                    let g = grad[i];
                    self.m[i] = beta1 * self.m[i] + (1.0 - beta1) * g;
                    self.v[i] = beta2 * self.v[i] + (1.0 - beta2) * g * g;
                    params[i] -= lr * (self.m[i] / c1) / ((self.v[i] / c2).sqrt() + eps);
                }
            }
            Optimizer::RmsProp { rho, eps } => {
                for i in 0..params.len() {
                    let g = grad[i];
                    self.v[i] = rho * self.v[i] + (1.0 - rho) * g * g;
                    params[i] -= lr * g / (self.v[i].sqrt() + eps);
                }
            }
        }
    }
}

/// How the gradient threshold (Table 4.1/6.1: 1) is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Clip {
    /// Scale each weight matrix and bias vector whose L2 norm exceeds the threshold down to it
    /// (the "l2norm" method of MATLAB's toolbox, which the thesis used).
    PerTensor,
    /// Scale the whole gradient when its global L2 norm exceeds the threshold.
    Global,
}

/// Clips `grad` in place to `threshold` (∞ = no clipping); returns the global norm before.
pub fn clip_gradient(net: &Mlp, grad: &mut [f64], threshold: f64, how: Clip) -> f64 {
    let global = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
    if !threshold.is_finite() {
        return global;
    }
    match how {
        Clip::Global => {
            if global > threshold {
                let k = threshold / global;
                grad.iter_mut().for_each(|g| *g *= k);
            }
        }
        Clip::PerTensor => {
            for r in net.tensors() {
                let g = &mut grad[r];
                let n = g.iter().map(|x| x * x).sum::<f64>().sqrt();
                if n > threshold {
                    let k = threshold / n;
                    g.iter_mut().for_each(|x| *x *= k);
                }
            }
        }
    }
    global
}
