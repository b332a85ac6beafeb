//! Typed handles and the arenas they index (after naga `arena/` and Cranelift `entity`).
//!
//! A handle is a `u32` newtype that can only index the arena of its own kind, so a
//! [`crate::ir::NeuronId`] can never be used where a [`crate::ir::PopId`] is meant. Handles are
//! dense (`0..len`), allocated in push order, never removed: handle order is creation order and is
//! the order every dump uses. Each handle prints the way the dumps show it (`pop3`, `n17`).

use std::fmt;
use std::marker::PhantomData;

/// A dense index into an [`Arena`].
pub trait Handle: Copy + Ord + fmt::Debug + fmt::Display {
    /// The handle of the `index`-th item.
    fn from_index(index: usize) -> Self;
    /// The position of the item in its arena.
    fn index(self) -> usize;
}

/// Defines a handle type printing as `<prefix><index>`.
macro_rules! handle {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(u32);

        impl $crate::arena::Handle for $name {
            fn from_index(index: usize) -> Self {
                // Arenas are bounded by the u32 range (checked in `Arena::push`).
                $name(u32::try_from(index).unwrap_or(u32::MAX))
            }
            fn index(self) -> usize {
                self.0 as usize
            }
        }

        #[allow(dead_code)]
        impl $name {
            /// The raw index (position in its arena).
            pub fn raw(self) -> u32 {
                self.0
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, concat!($prefix, "{}"), self.0)
            }
        }

        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                std::fmt::Display::fmt(self, f)
            }
        }
    };
}
pub(crate) use handle;

/// A growable vector of `T` indexed only by handles of type `H`.
#[derive(Clone, PartialEq)]
pub struct Arena<H, T> {
    items: Vec<T>,
    _handle: PhantomData<H>,
}

impl<H: Handle, T> Default for Arena<H, T> {
    fn default() -> Self {
        Arena {
            items: Vec::new(),
            _handle: PhantomData,
        }
    }
}

impl<H: Handle, T: fmt::Debug> fmt::Debug for Arena<H, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map().entries(self.iter()).finish()
    }
}

impl<H: Handle, T> Arena<H, T> {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `item` and returns its handle. Arenas hold at most `u32::MAX` items; beyond
    /// that the handle saturates (no network comes near it: targets have thousands of neurons).
    pub fn push(&mut self, item: T) -> H {
        let h = H::from_index(self.items.len());
        self.items.push(item);
        h
    }

    /// The item behind `h`, or `None` if `h` belongs to another (longer) arena.
    pub fn get(&self, h: H) -> Option<&T> {
        self.items.get(h.index())
    }

    /// Mutable access to the item behind `h`.
    pub fn get_mut(&mut self, h: H) -> Option<&mut T> {
        self.items.get_mut(h.index())
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True if the arena holds no item.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Items with their handles, in handle order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (H, &T)> + '_ {
        self.items
            .iter()
            .enumerate()
            .map(|(i, t)| (H::from_index(i), t))
    }

    /// All handles, in order.
    pub fn handles(&self) -> impl ExactSizeIterator<Item = H> + use<H, T> {
        (0..self.items.len()).map(H::from_index)
    }

    /// The items as a slice (position = handle index).
    pub fn as_slice(&self) -> &[T] {
        &self.items
    }
}

impl<H: Handle, T> std::ops::Index<H> for Arena<H, T> {
    type Output = T;
    /// Panics only if `h` comes from a different arena: handles are created by `push` on this
    /// arena, and arenas never shrink, so a handle of the same network is always in range.
    fn index(&self, h: H) -> &T {
        &self.items[h.index()]
    }
}

impl<H: Handle, T> std::ops::IndexMut<H> for Arena<H, T> {
    fn index_mut(&mut self, h: H) -> &mut T {
        &mut self.items[h.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    handle!(
        /// Test handle.
        Th,
        "t"
    );

    #[test]
    fn handles_are_dense_and_print_with_prefix() {
        let mut a: Arena<Th, &str> = Arena::new();
        let x = a.push("x");
        let y = a.push("y");
        assert_eq!(x.to_string(), "t0");
        assert_eq!(format!("{y:?}"), "t1");
        assert_eq!(a[y], "y");
        assert_eq!(a.get(Th::from_index(2)), None);
        let hs: Vec<String> = a.handles().map(|h| h.to_string()).collect();
        assert_eq!(hs, ["t0", "t1"]);
    }
}
