//! The statistics of the evaluation: FID, diversity, accuracy.
//!
//! FID (Heusel et al. 2017) between two sets of embeddings with means `mu_a`, `mu_b` and
//! covariances `S_a`, `S_b`: `FID = |mu_a - mu_b|^2 + Tr(S_a + S_b - 2 (S_a S_b)^(1/2))`. The trace
//! of the matrix square root is computed as `sum_i sqrt(lambda_i)` over the eigenvalues of the
//! symmetric matrix `S_a^(1/2) S_b S_a^(1/2)`, which has the same eigenvalues as `S_a S_b`.
//! Diversity (as in ACTOR / HumanAct12 evaluations): the mean Euclidean distance between the
//! embeddings of `pairs` randomly drawn pairs.

/// Mean and covariance (divided by `n - 1`) of row vectors.
pub fn mean_cov(rows: &[Vec<f32>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = rows.len();
    let d = rows.first().map_or(0, Vec::len);
    let mut mu = vec![0.0f64; d];
    for r in rows {
        for (m, v) in mu.iter_mut().zip(r) {
            *m += f64::from(*v) / n as f64;
        }
    }
    let mut cov = vec![vec![0.0f64; d]; d];
    for r in rows {
        for i in 0..d {
            let di = f64::from(r[i]) - mu[i];
            for j in 0..d {
                cov[i][j] += di * (f64::from(r[j]) - mu[j]);
            }
        }
    }
    let denom = (n.max(2) - 1) as f64;
    for row in &mut cov {
        for c in row.iter_mut() {
            *c /= denom;
        }
    }
    (mu, cov)
}

/// Eigenvalues and eigenvectors (columns) of a symmetric matrix, by cyclic Jacobi rotations.
pub fn symmetric_eigen(m: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>().max(1e-300);
        if off <= 1e-26 * scale {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                let t = sign / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (row_p, row_q) = (a[p].clone(), a[q].clone());
                for (k, (apk, aqk)) in row_p.into_iter().zip(row_q).enumerate() {
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

fn matmul(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    let m = b.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| {
            (0..m)
                .map(|j| (0..b.len()).map(|k| a[i][k] * b[k][j]).sum())
                .collect()
        })
        .collect()
}

/// The symmetric square root `V diag(sqrt(max(lambda, 0))) V^T`.
fn sqrt_psd(m: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let (w, v) = symmetric_eigen(m);
    let n = m.len();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    (0..n)
                        .map(|k| v[i][k] * w[k].max(0.0).sqrt() * v[j][k])
                        .sum()
                })
                .collect()
        })
        .collect()
}

/// Fréchet distance between two sets of embeddings (formula in the module doc).
pub fn fid(a: &[Vec<f32>], b: &[Vec<f32>]) -> f64 {
    let (mu_a, s_a) = mean_cov(a);
    let (mu_b, s_b) = mean_cov(b);
    let mean_term: f64 = mu_a.iter().zip(&mu_b).map(|(x, y)| (x - y) * (x - y)).sum();
    let root_a = sqrt_psd(&s_a);
    let inner = matmul(&matmul(&root_a, &s_b), &root_a);
    let (w, _) = symmetric_eigen(&inner);
    let tr_sqrt: f64 = w.iter().map(|l| l.max(0.0).sqrt()).sum();
    let tr: f64 = (0..s_a.len()).map(|i| s_a[i][i] + s_b[i][i]).sum();
    mean_term + tr - 2.0 * tr_sqrt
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn eigen_reconstructs_the_matrix() {
        let m = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, -0.2],
            vec![0.5, -0.2, 2.0],
        ];
        let (w, v) = symmetric_eigen(&m);
        for i in 0..3 {
            for j in 0..3 {
                let r: f64 = (0..3).map(|k| v[i][k] * w[k] * v[j][k]).sum();
                assert!((r - m[i][j]).abs() < 1e-10, "{i},{j}: {r} vs {}", m[i][j]);
            }
        }
        assert!((w.iter().sum::<f64>() - 9.0).abs() < 1e-10);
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
