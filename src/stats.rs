//! The statistics of the evaluation: FID, diversity, accuracy.
//!
//! FID (Heusel et al. 2017) between two sets of embeddings with means `mu_a`, `mu_b` and
//! covariances `S_a`, `S_b`: `FID = |mu_a - mu_b|^2 + Tr(S_a + S_b - 2 (S_a S_b)^(1/2))`. The trace
//! of the matrix square root is computed as `sum_i sqrt(lambda_i)` over the eigenvalues of the
//! symmetric matrix `S_a^(1/2) S_b S_a^(1/2)`, which has the same eigenvalues as `S_a S_b`
//! (eigen-decompositions by nalgebra's `SymmetricEigen`).
//! Diversity (as in ACTOR / HumanAct12 evaluations): the mean Euclidean distance between the
//! embeddings of `pairs` randomly drawn pairs.

use nalgebra::{DMatrix, DVector};

/// Mean and covariance (divided by `n - 1`) of row vectors.
pub fn mean_cov(rows: &[Vec<f32>]) -> (DVector<f64>, DMatrix<f64>) {
    let n = rows.len();
    let d = rows.first().map_or(0, Vec::len);
    let mut mu = DVector::zeros(d);
    for r in rows {
        for (m, v) in mu.iter_mut().zip(r) {
            *m += f64::from(*v) / n as f64;
        }
    }
    let mut cov = DMatrix::zeros(d, d);
    for r in rows {
        for i in 0..d {
            let di = f64::from(r[i]) - mu[i];
            for j in 0..d {
                cov[(i, j)] += di * (f64::from(r[j]) - mu[j]);
            }
        }
    }
    (mu, cov / (n.max(2) - 1) as f64)
}

/// The symmetric square root `V diag(sqrt(max(lambda, 0))) V^T` of a symmetric matrix.
fn sqrt_psd(m: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = m.clone().symmetric_eigen();
    let roots = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
    &eig.eigenvectors * DMatrix::from_diagonal(&roots) * eig.eigenvectors.transpose()
}

/// Fréchet distance between two sets of embeddings (formula in the module doc).
pub fn fid(a: &[Vec<f32>], b: &[Vec<f32>]) -> f64 {
    let (mu_a, s_a) = mean_cov(a);
    let (mu_b, s_b) = mean_cov(b);
    let mean_term = (&mu_a - &mu_b).norm_squared();
    let root_a = sqrt_psd(&s_a);
    let inner = &root_a * &s_b * &root_a;
    let tr_sqrt: f64 = inner
        .symmetric_eigenvalues()
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .sum();
    mean_term + s_a.trace() + s_b.trace() - 2.0 * tr_sqrt
}

/// Mean distance between `pairs` pairs of rows drawn with a SplitMix64 stream from `seed`.
pub fn diversity(rows: &[Vec<f32>], pairs: usize, seed: u64) -> f64 {
    if rows.len() < 2 || pairs == 0 {
        return 0.0;
    }
    let mut rng = sampler::rng::Rng::new(seed, 0);
    let n = rows.len() as u64;
    let mut sum = 0.0;
    for _ in 0..pairs {
        let i = (rng.next_u64() % n) as usize;
        let mut j = (rng.next_u64() % (n - 1)) as usize;
        if j >= i {
            j += 1;
        }
        let d: f64 = rows[i]
            .iter()
            .zip(&rows[j])
            .map(|(x, y)| f64::from(x - y).powi(2))
            .sum();
        sum += d.sqrt();
    }
    sum / pairs as f64
}

/// Multimodality (the HumanAct12 protocol, Guo et al. 2020): the mean Euclidean distance between
/// two different samples of the same class, `mean_c mean_{i<j in c} |e_i - e_j|`, over every pair
/// within each class of at least two samples (classes weighted equally); 0 if there is none.
pub fn multimodality(rows: &[Vec<f32>], classes: &[usize]) -> f64 {
    let mut groups: std::collections::BTreeMap<usize, Vec<&Vec<f32>>> = Default::default();
    for (r, c) in rows.iter().zip(classes) {
        groups.entry(*c).or_default().push(r);
    }
    let mut per_class = Vec::new();
    for g in groups.values().filter(|g| g.len() >= 2) {
        let (mut sum, mut n) = (0.0, 0usize);
        for i in 0..g.len() {
            for j in i + 1..g.len() {
                let d: f64 = g[i]
                    .iter()
                    .zip(g[j])
                    .map(|(x, y)| f64::from(x - y).powi(2))
                    .sum();
                sum += d.sqrt();
                n += 1;
            }
        }
        per_class.push(sum / n as f64);
    }
    if per_class.is_empty() {
        0.0
    } else {
        per_class.iter().sum::<f64>() / per_class.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multimodality_is_the_mean_distance_within_a_class() {
        // Class 0: points 0 and 3 apart (distance 3); class 1: 0, 1, 2 on a line (1, 2, 1);
        // class 2 has one sample and no pair.
        let rows = vec![
            vec![0.0, 0.0],
            vec![3.0, 0.0],
            vec![0.0, 0.0],
            vec![0.0, 1.0],
            vec![0.0, 2.0],
            vec![9.0, 9.0],
        ];
        let classes = [0, 0, 1, 1, 1, 2];
        let m = multimodality(&rows, &classes);
        assert!((m - (3.0 + 4.0 / 3.0) / 2.0).abs() < 1e-12, "{m}");
        assert_eq!(multimodality(&rows[..1], &classes[..1]), 0.0);
    }

    fn gaussian(n: usize, d: usize, shift: f32, scale: f32, seed: u64) -> Vec<Vec<f32>> {
        let mut rng = sampler::rng::Rng::new(seed, 0);
        (0..n)
            .map(|_| {
                rng.normals(d)
                    .iter()
                    .enumerate()
                    .map(|(k, z)| shift + scale * (k as f32 + 1.0).sqrt() * z)
                    .collect()
            })
            .collect()
    }

    #[test]
    fn square_root_squares_to_the_matrix() {
        let m = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0]);
        let r = sqrt_psd(&m);
        assert!((&r * &r - &m).amax() < 1e-10, "{}", &r * &r);
        assert!((&r - r.transpose()).amax() < 1e-12, "symmetric");
    }

    #[test]
    fn covariance_divides_by_n_minus_one() {
        let (mu, cov) = mean_cov(&[vec![1.0, 2.0], vec![3.0, 2.0], vec![5.0, 2.0]]);
        assert_eq!(mu.as_slice(), &[3.0, 2.0]);
        assert_eq!(cov.as_slice(), &[4.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn fid_of_gaussians_matches_the_closed_form() {
        // Same covariance, means apart by `shift` in every one of d dimensions: FID -> d shift^2.
        let a = gaussian(4000, 4, 0.0, 1.0, 1);
        let b = gaussian(4000, 4, 0.5, 1.0, 2);
        let f = fid(&a, &b);
        assert!((f - 1.0).abs() < 0.15, "fid {f}");
        // Scaled covariance: diag(k+1) vs 4 diag(k+1): Tr = 10 + 40 - 2*2*10 = 10.
        let c = gaussian(4000, 4, 0.0, 2.0, 3);
        let f = fid(&a, &c);
        assert!((f - 10.0).abs() < 1.0, "fid {f}");
        assert!(fid(&a, &a).abs() < 1e-6);
    }

    #[test]
    fn diversity_of_unit_gaussians() {
        // E|x - y| for x, y ~ N(0, I_d) is about sqrt(2 d) for large d.
        let a: Vec<Vec<f32>> = gaussian(2000, 64, 0.0, 1.0, 5)
            .into_iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .map(|(k, v)| v / (k as f32 + 1.0).sqrt())
                    .collect()
            })
            .collect();
        let d = diversity(&a, 2000, 0);
        assert!((d - (128.0f64).sqrt()).abs() < 0.3, "diversity {d}");
        assert_eq!(d, diversity(&a, 2000, 0));
    }
}
