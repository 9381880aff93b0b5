//! Typed variable descriptors: which domain and variable id, and what Rust type it decodes to.

use super::codec::Decode;
use super::constants::Domain;
use std::marker::PhantomData;

/// A readable TraCI variable of one domain whose value decodes to `T`.
///
/// The same descriptor serves a getter ([`Batch::get`](super::Batch::get)) and a
/// subscription lookup ([`SubscriptionStore::get`](super::SubscriptionStore::get)), so both
/// decode with the same [`Decode`] implementation. The domain modules define them, e.g.
/// [`vehicle::SPEED`](super::vehicle::SPEED).
pub struct Var<T> {
    /// The domain the variable belongs to.
    pub domain: Domain,
    /// The variable id.
    pub id: u8,
    _type: PhantomData<fn() -> T>,
}

impl<T: Decode> Var<T> {
    /// A descriptor for variable `id` of `domain`.
    pub const fn new(domain: Domain, id: u8) -> Self {
        Var {
            domain,
            id,
            _type: PhantomData,
        }
    }
}

// Manual impls: derives would demand `T: Clone` etc.
impl<T> Clone for Var<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Var<T> {}
impl<T> std::fmt::Debug for Var<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Var({}, 0x{:02x})", self.domain, self.id)
    }
}

/// Declares single-call async client methods, each running the batch method of the same name
/// in its own round trip.
macro_rules! single_calls {
    ($($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty;)*) => {
        impl $crate::traci::client::TraciClient {
            $($(#[$doc])*
            #[doc = ""]
            #[doc = concat!("One round trip; the batch form is [`Batch::", stringify!($name), "`](crate::traci::Batch::", stringify!($name), ").")]
            pub async fn $name(&mut self $(, $arg: $ty)*) -> Result<$ret, $crate::traci::error::TraciError> {
                self.call(|b| b.$name($($arg),*)).await
            })*
        }
    };
}
pub(crate) use single_calls;
