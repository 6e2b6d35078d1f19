//! Typed indices: an index of one space cannot be passed where another is meant. Each is a
//! `u32` newtype (`#[repr(transparent)]`, no run-time cost); the optional ones keep `u32::MAX`
//! as their "none", as `Option<NonMaxU32>` would.

/// Defines a `u32` index newtype with `new(usize)` and `index() -> usize`.
macro_rules! index_type {
    ($(#[$doc:meta])* $vis:vis struct $name:ident;) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
        #[repr(transparent)]
        $vis struct $name(u32);

        impl $name {
            /// The index `i` (which must be below `u32::MAX`).
            #[inline]
            $vis const fn new(i: usize) -> Self {
                debug_assert!(i < u32::MAX as usize);
                Self(i as u32)
            }

            /// As a `usize`, for indexing.
            #[inline]
            pub const fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

index_type! {
    /// A generator (follower) id: its index in the point slice given to
    /// [`crate::VoronoiCells::compute`] (and in [`crate::Coverage::positions_world`]).
    pub struct GeneratorId;
}

index_type! {
    /// A vertex of the triangulation, in its internal (Morton) order: vertex `k < n` is the
    /// "slot" of one generator, the ghosts are `n .. n + 4`.
    pub(crate) struct VertexId;
}

index_type! {
    /// A half-edge of the triangulation: `3 t + k` is edge `k` of triangle `t`, running from
    /// vertex `tri[e]` to `tri[next(e)]` with the triangle on its left.
    pub(crate) struct HalfEdge;
}

index_type! {
    /// A 0-based mesh index of the leader domain (mesh number − 1).
    pub(crate) struct MeshIndex;
}

impl HalfEdge {
    /// The next half-edge of the same triangle (counter-clockwise).
    #[inline]
    pub(crate) const fn next(self) -> Self {
        if self.0 % 3 == 2 { Self(self.0 - 2) } else { Self(self.0 + 1) }
    }

    /// The previous half-edge of the same triangle.
    #[inline]
    pub(crate) const fn prev(self) -> Self {
        if self.0.is_multiple_of(3) { Self(self.0 + 2) } else { Self(self.0 - 1) }
    }

    /// The triangle's index (`e / 3`).
    #[inline]
    pub(crate) const fn triangle(self) -> usize {
        (self.0 / 3) as usize
    }

    /// Half-edge 0 of the triangle (`e − e mod 3`).
    #[inline]
    pub(crate) const fn first(self) -> Self {
        Self(self.0 - self.0 % 3)
    }

    /// Half-edge `k` (0, 1 or 2) of the triangle whose first half-edge is `self`.
    #[inline]
    pub(crate) const fn at(self, k: u32) -> Self {
        Self(self.0 + k)
    }
}

/// Defines an `Option<$some>` stored in a `u32`, `u32::MAX` meaning none.
macro_rules! optional_index_type {
    ($(#[$doc:meta])* $vis:vis struct $name:ident($some:ident);) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(transparent)]
        $vis struct $name(u32);

        impl $name {
            /// None.
            $vis const NONE: Self = Self(u32::MAX);

            /// Some `id`.
            #[inline]
            $vis const fn some(id: $some) -> Self {
                Self(id.0)
            }

            /// The id, if any.
            #[inline]
            $vis const fn get(self) -> Option<$some> {
                if self.0 == u32::MAX { None } else { Some($some(self.0)) }
            }
        }

        impl From<$some> for $name {
            #[inline]
            fn from(id: $some) -> Self {
                Self::some(id)
            }
        }
    };
}

optional_index_type! {
    /// The opposite half-edge, or none on the hull.
    pub(crate) struct Twin(HalfEdge);
}

optional_index_type! {
    /// A follower's hysteresis memory: the mesh it was last located in, or none yet.
    pub(crate) struct MaybeMesh(MeshIndex);
}
