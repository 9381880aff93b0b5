//! Proves libtorch is linked and computes: a tiny matrix product and a gradient.
use tch::{Kind, Tensor};

#[test]
fn small_tch_computation_is_right() {
    let a = Tensor::of_slice(&[1.0f32, 2.0, 3.0, 4.0]).reshape(&[2, 2]);
    let b = Tensor::of_slice(&[5.0f32, 6.0, 7.0, 8.0]).reshape(&[2, 2]);
    let c = a.matmul(&b);
    let got: Vec<f32> = Vec::from(&c.reshape(&[-1]));
    assert_eq!(got, vec![19.0, 22.0, 43.0, 50.0]);

    let x = Tensor::of_slice(&[3.0f64]).set_requires_grad(true);
    let y = (&x * &x).sum(Kind::Double);
    y.backward();
    let g: Vec<f64> = Vec::from(&x.grad());
    assert_eq!(g, vec![6.0]);
}
