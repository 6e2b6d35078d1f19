//! The open registry of coverage laws: `followers.law` name → constructor.

use super::{BlockJacobi, CoverageLaw, Lloyd, TvdC, TvdD1};
use crate::config::FollowersConfig;
use crate::error::FollowerError;
use herd_core::InvalidKey;
use std::sync::Arc;

/// Builds a law from the (validated) `[followers]` table.
pub type LawConstructor = Arc<dyn Fn(&FollowersConfig) -> Result<Box<dyn CoverageLaw>, FollowerError> + Send + Sync>;

/// The coverage laws `followers.law` may name, in registration order.
///
/// `Default` holds the built-ins `lloyd`, `tvd-d1`, `tvd-c` and `block-jacobi`;
/// [`Self::register`] adds more (see [`CoverageLaw`] for an example). Cheap to clone (the
/// constructors are shared).
#[derive(Clone)]
pub struct LawRegistry {
    entries: Vec<(String, LawConstructor)>,
}

impl std::fmt::Debug for LawRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LawRegistry").field("names", &self.names().collect::<Vec<_>>()).finish()
    }
}

impl Default for LawRegistry {
    fn default() -> Self {
        let mut me = Self::empty();
        me.register(Lloyd::NAME, |_: &FollowersConfig| Ok(Box::new(Lloyd) as Box<dyn CoverageLaw>));
        me.register(TvdD1::NAME, |_: &FollowersConfig| Ok(Box::new(TvdD1::new()) as Box<dyn CoverageLaw>));
        me.register(TvdC::NAME, |_: &FollowersConfig| Ok(Box::new(TvdC::new()) as Box<dyn CoverageLaw>));
        me.register(BlockJacobi::NAME, |_: &FollowersConfig| Ok(Box::new(BlockJacobi) as Box<dyn CoverageLaw>));
        me
    }
}

impl LawRegistry {
    /// The names of the built-in laws, in the order `Default` registers them.
    pub const BUILT_IN: &'static [&'static str] = &[Lloyd::NAME, TvdD1::NAME, TvdC::NAME, BlockJacobi::NAME];

    /// A registry with no laws at all.
    pub fn empty() -> Self {
        Self { entries: Vec::new() }
    }

    /// Registers `constructor` under `name`, replacing a law already registered under it (which
    /// keeps its place in [`Self::names`]).
    pub fn register<F>(&mut self, name: impl Into<String>, constructor: F) -> &mut Self
    where
        F: Fn(&FollowersConfig) -> Result<Box<dyn CoverageLaw>, FollowerError> + Send + Sync + 'static,
    {
        self.register_constructor(name, Arc::new(constructor))
    }

    /// [`Self::register`] with a constructor that is already shared (e.g. taken from another
    /// registry).
    pub fn register_constructor(&mut self, name: impl Into<String>, constructor: LawConstructor) -> &mut Self {
        let name = name.into();
        match self.entries.iter_mut().find(|(n, _)| *n == name) {
            Some(entry) => entry.1 = constructor,
            None => self.entries.push((name, constructor)),
        }
        self
    }

    /// The registered names, in registration order.
    pub fn names(&self) -> impl Iterator<Item = &str> + '_ {
        self.entries.iter().map(|(n, _)| n.as_str())
    }

    /// True when a law is registered under `name`.
    pub fn contains(&self, name: &str) -> bool {
        self.entries.iter().any(|(n, _)| n == name)
    }

    /// `Ok` when `name` is registered; otherwise the error (key `law`) that names it and lists
    /// the registered laws.
    pub fn check(&self, name: &str) -> Result<(), InvalidKey> {
        if self.contains(name) { Ok(()) } else { Err(unknown_law(name, self.names())) }
    }

    /// Builds the law `cfg.law` names. An unknown name is a [`FollowerError::Config`] error
    /// with key `law` that lists the registered names.
    pub fn build(&self, cfg: &FollowersConfig) -> Result<Box<dyn CoverageLaw>, FollowerError> {
        match self.entries.iter().find(|(n, _)| *n == cfg.law) {
            Some((_, constructor)) => constructor(cfg),
            None => Err(unknown_law(&cfg.law, self.names()).into()),
        }
    }
}

/// `Ok` when `name` is one of `names`; otherwise the `law` error.
pub(crate) fn check_law_name(name: &str, names: &[&str]) -> Result<(), InvalidKey> {
    if names.contains(&name) { Ok(()) } else { Err(unknown_law(name, names.iter().copied())) }
}

fn unknown_law<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> InvalidKey {
    let registered = names.collect::<Vec<_>>().join(", ");
    InvalidKey::new("law", format!("unknown coverage law {name:?}; registered laws: {registered}"))
}

/// The built-in law named `name` (used by [`crate::Coverage::new`] without a registry).
pub(crate) fn built_in(name: &str) -> Option<Box<dyn CoverageLaw>> {
    Some(match name {
        Lloyd::NAME => Box::new(Lloyd),
        TvdD1::NAME => Box::new(TvdD1::new()),
        TvdC::NAME => Box::new(TvdC::new()),
        BlockJacobi::NAME => Box::new(BlockJacobi),
        _ => return None,
    })
}
