//! The network's node count `N`, chosen once.
//!
//! The controller is generic over `N` (a const generic of [`ismc_nn::IsmcNn`]), and a scenario
//! file fixes it by the length of `controller.ismc-nn.l`, 1 to [`MAX_NODES`]. Everything that
//! holds an `N`-dependent value holds a [`Nodes`] of it: one variant per node count, matched
//! where the value is used (building the controller, a sample's step), so that the code around
//! it (the commands, the runner, the sample loop) is compiled once, not once per node count,
//! while each controller's step stays monomorphised for its own `N`.
//!
//! A [`Family`] names the type at each node count (`IsmcNnSection<N>`, `IsmcNn<f64, N>`, ...)
//! and [`ByNodes`] is the [`Nodes`] of a family. [`with_nodes!`](crate::with_nodes) runs the same
//! code on whichever variant a value holds; [`map_nodes!`](crate::map_nodes) maps it to another
//! family at the same node count.

/// The most network nodes a scenario may ask for.
pub const MAX_NODES: usize = 8;

/// One value of `A` to `H`: the value at node count 1 to 8. Serialized as the value it holds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
#[allow(missing_docs)]
pub enum Nodes<A, B, C, D, E, F, G, H> {
    N1(A),
    N2(B),
    N3(C),
    N4(D),
    N5(E),
    N6(F),
    N7(G),
    N8(H),
}

/// A type for each node count `N`: [`Family::At<N>`].
pub trait Family {
    /// The type at node count `N`.
    type At<const N: usize>;
}

/// A value of family `F` at the node count a scenario gives.
pub type ByNodes<F> = Nodes<
    <F as Family>::At<1>,
    <F as Family>::At<2>,
    <F as Family>::At<3>,
    <F as Family>::At<4>,
    <F as Family>::At<5>,
    <F as Family>::At<6>,
    <F as Family>::At<7>,
    <F as Family>::At<8>,
>;

/// `with_nodes!(value, x => expr)`: `expr` with `x` bound to the value a [`Nodes`] (or a
/// reference to one) holds, whatever its node count; every arm must give the same type.
#[macro_export]
macro_rules! with_nodes {
    ($value:expr, $bind:pat => $body:expr) => {
        match $value {
            $crate::nodes::Nodes::N1($bind) => $body,
            $crate::nodes::Nodes::N2($bind) => $body,
            $crate::nodes::Nodes::N3($bind) => $body,
            $crate::nodes::Nodes::N4($bind) => $body,
            $crate::nodes::Nodes::N5($bind) => $body,
            $crate::nodes::Nodes::N6($bind) => $body,
            $crate::nodes::Nodes::N7($bind) => $body,
            $crate::nodes::Nodes::N8($bind) => $body,
        }
    };
}

/// `map_nodes!(value, x => expr)`: the [`Nodes`] at the same node count that holds `expr`, with
/// `x` bound to the value `value` holds.
#[macro_export]
macro_rules! map_nodes {
    ($value:expr, $bind:pat => $body:expr) => {
        match $value {
            $crate::nodes::Nodes::N1($bind) => $crate::nodes::Nodes::N1($body),
            $crate::nodes::Nodes::N2($bind) => $crate::nodes::Nodes::N2($body),
            $crate::nodes::Nodes::N3($bind) => $crate::nodes::Nodes::N3($body),
            $crate::nodes::Nodes::N4($bind) => $crate::nodes::Nodes::N4($body),
            $crate::nodes::Nodes::N5($bind) => $crate::nodes::Nodes::N5($body),
            $crate::nodes::Nodes::N6($bind) => $crate::nodes::Nodes::N6($body),
            $crate::nodes::Nodes::N7($bind) => $crate::nodes::Nodes::N7($body),
            $crate::nodes::Nodes::N8($bind) => $crate::nodes::Nodes::N8($body),
        }
    };
}

pub use crate::{map_nodes, with_nodes};

impl<A, B, C, D, E, F, G, H> Nodes<A, B, C, D, E, F, G, H> {
    /// The node count `N`, 1 to [`MAX_NODES`].
    pub fn count(&self) -> usize {
        match self {
            Nodes::N1(_) => 1,
            Nodes::N2(_) => 2,
            Nodes::N3(_) => 3,
            Nodes::N4(_) => 4,
            Nodes::N5(_) => 5,
            Nodes::N6(_) => 6,
            Nodes::N7(_) => 7,
            Nodes::N8(_) => 8,
        }
    }

    /// The same node count, holding a reference to the value.
    pub fn as_ref(&self) -> Nodes<&A, &B, &C, &D, &E, &F, &G, &H> {
        map_nodes!(self, x => x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Arrays;
    impl Family for Arrays {
        type At<const N: usize> = [u8; N];
    }

    fn sum<const N: usize>(a: &[u8; N]) -> usize {
        a.iter().map(|&x| usize::from(x)).sum::<usize>() + N
    }

    /// Each variant is matched to its own count, and code generic over `N` runs on it.
    #[test]
    fn the_count_is_the_variant_and_generic_code_sees_it() {
        let values: [ByNodes<Arrays>; 3] =
            [Nodes::N1([7]), Nodes::N3([1, 2, 3]), Nodes::N8([1; 8])];
        let counts: Vec<usize> = values.iter().map(Nodes::count).collect();
        assert_eq!(counts, [1, 3, 8]);
        let sums: Vec<usize> = values.iter().map(|v| with_nodes!(v, a => sum(a))).collect();
        assert_eq!(sums, [7 + 1, 6 + 3, 8 + 8]);
        let doubled = map_nodes!(&values[1], a => a.map(|x| 2 * x));
        assert_eq!(doubled, Nodes::N3([2, 4, 6]));
        assert_eq!(serde_json::to_string(&values[1]).expect("JSON"), "[1,2,3]");
    }
}
