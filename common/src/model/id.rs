//! Robot ids: 1-based, as the dissertation numbers its robots and as every CLI flag, JSON field
//! and record names them. An id is checked once, where it enters (a flag, a wire sample, a
//! record), and is a [`RobotId`] from then on; per-robot data lives in an [`IdVec`], so no
//! array in the tree has an unused slot 0 or an `id − 1` of its own.

use std::num::NonZeroU32;

use serde::{Deserialize, Serialize};

/// A robot's id, from 1.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    bincode::Encode,
    bincode::Decode,
)]
#[serde(transparent)]
pub struct RobotId(NonZeroU32);

impl RobotId {
    /// The first robot.
    pub const FIRST: Self = Self(NonZeroU32::MIN);

    /// The id `raw`, if it is one (ids start at 1).
    #[inline]
    pub const fn new(raw: u32) -> Option<Self> {
        match NonZeroU32::new(raw) {
            Some(n) => Some(Self(n)),
            None => None,
        }
    }

    /// The robot at `index` in id order (index 0 is robot 1).
    ///
    /// # Panics
    /// If `index + 1` does not fit a `u32`; robot counts are bounded far below that by
    /// [`crate::run::config::MAX_ROBOTS`].
    #[inline]
    pub fn from_index(index: usize) -> Self {
        u32::try_from(index + 1)
            .ok()
            .and_then(Self::new)
            .expect("a robot index is bounded by MAX_ROBOTS")
    }

    /// The id as a number, as it goes on the wire and into files.
    #[inline]
    pub const fn get(self) -> u32 {
        self.0.get()
    }

    /// Position in id order (robot 1 is index 0).
    #[inline]
    pub const fn index(self) -> usize {
        (self.0.get() - 1) as usize
    }

    /// Robots `1..=count`, in id order.
    pub fn all(count: usize) -> impl DoubleEndedIterator<Item = Self> + ExactSizeIterator {
        (0..count).map(Self::from_index)
    }
}

impl std::fmt::Display for RobotId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

/// One value per robot of a run, indexed by [`RobotId`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct IdVec<T>(Vec<T>);

impl<T> IdVec<T> {
    /// `count` robots, each starting with `f(id)`.
    pub fn from_fn(count: usize, f: impl FnMut(RobotId) -> T) -> Self {
        Self(RobotId::all(count).map(f).collect())
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no robots.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Robot `id`'s value, if the run has that robot.
    pub fn get(&self, id: RobotId) -> Option<&T> {
        self.0.get(id.index())
    }

    /// Robot `id`'s value, mutably, if the run has that robot.
    pub fn get_mut(&mut self, id: RobotId) -> Option<&mut T> {
        self.0.get_mut(id.index())
    }

    /// Robot `raw`'s value, for a number that came from outside (wire, file): `None` for 0 and
    /// for ids the run does not have.
    pub fn get_raw(&self, raw: u32) -> Option<&T> {
        RobotId::new(raw).and_then(|id| self.get(id))
    }

    /// Every value with its id, in id order.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = (RobotId, &T)> + ExactSizeIterator {
        self.0
            .iter()
            .enumerate()
            .map(|(i, v)| (RobotId::from_index(i), v))
    }

    /// Every value with its id, mutably.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (RobotId, &mut T)> {
        self.0
            .iter_mut()
            .enumerate()
            .map(|(i, v)| (RobotId::from_index(i), v))
    }

    /// The values in id order.
    pub fn values(&self) -> &[T] {
        &self.0
    }

    /// The values in id order, mutably.
    pub fn values_mut(&mut self) -> &mut [T] {
        &mut self.0
    }

    /// Whether `id` belongs to this run.
    pub fn contains(&self, id: RobotId) -> bool {
        id.index() < self.0.len()
    }
}

impl<T: Clone> IdVec<T> {
    /// `count` robots, each starting with `value`.
    pub fn filled(count: usize, value: T) -> Self {
        Self(vec![value; count])
    }

    /// Sets every robot's value.
    pub fn fill(&mut self, value: T) {
        self.0.fill(value);
    }
}

impl<T> From<Vec<T>> for IdVec<T> {
    /// Robot 1 takes the first value.
    fn from(v: Vec<T>) -> Self {
        Self(v)
    }
}

impl<T> std::ops::Index<RobotId> for IdVec<T> {
    type Output = T;

    /// # Panics
    /// If the run has no robot `id`: ids are checked where they enter.
    fn index(&self, id: RobotId) -> &T {
        &self.0[id.index()]
    }
}

impl<T> std::ops::IndexMut<RobotId> for IdVec<T> {
    fn index_mut(&mut self, id: RobotId) -> &mut T {
        &mut self.0[id.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_start_at_one_and_index_from_zero() {
        assert_eq!(RobotId::new(0), None);
        let id = RobotId::new(3).unwrap();
        assert_eq!((id.get(), id.index()), (3, 2));
        assert_eq!(RobotId::from_index(2), id);
        assert_eq!(id.to_string(), "3");
        assert_eq!(RobotId::FIRST.get(), 1);
    }

    #[test]
    fn an_id_vec_holds_one_value_per_robot() {
        let mut v = IdVec::from_fn(3, |id| id.get() * 10);
        assert_eq!(v[RobotId::FIRST], 10);
        v[RobotId::new(3).unwrap()] += 1;
        assert_eq!(v.values(), &[10, 20, 31]);
        assert_eq!(v.get_raw(0), None);
        assert_eq!(v.get_raw(4), None);
        assert_eq!(v.get_raw(2), Some(&20));
        let ids: Vec<u32> = v.iter().map(|(id, _)| id.get()).collect();
        assert_eq!(ids, [1, 2, 3]);
    }

    #[test]
    fn an_id_serializes_as_its_number_and_zero_is_refused() {
        let id: RobotId =
            toml::from_str::<std::collections::BTreeMap<String, RobotId>>("a = 7").unwrap()["a"];
        assert_eq!(id.get(), 7);
        assert!(toml::from_str::<std::collections::BTreeMap<String, RobotId>>("a = 0").is_err());
    }
}
