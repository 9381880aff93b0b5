//! Subscriptions: the request types and the per-step [`SubscriptionStore`].
//!
//! SUMO pushes subscribed values with every step reply. The store keeps a copy of the step's
//! blocks and an index into them (object id -> variable -> value bytes); values are decoded
//! on lookup by the same [`Decode`] implementations the getters use. Steady-state steps
//! allocate nothing: the buffers and the id maps are reused.

use super::codec::{decode_exact, Decode, RawCommand, Reader};
use super::constants::{Domain, INVALID_DOUBLE};
use super::error::{TraciError, WireError};
use super::variable::Var;
use std::collections::HashMap;
use std::ops::Range;

/// "Subscribe for the whole run": SUMO reads INVALID begin/end as no time limit.
pub const WHOLE_RUN: (f64, f64) = (INVALID_DOUBLE, INVALID_DOUBLE);

/// A context subscription: every object of `object_domain` within `range` metres of the ego
/// (ego included, as SUMO does when no filter is set), with the variables `vars`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContextSubscription {
    /// Domain of the ego object (the command is `0x80 + domain`).
    pub ego_domain: Domain,
    /// Id of the ego object.
    pub ego: String,
    /// Domain of the objects reported.
    pub object_domain: Domain,
    /// Euclidean radius around the ego, metres.
    pub range: f64,
    /// Variable ids reported for each object.
    pub vars: Vec<u8>,
    /// Begin and end time (s); [`WHOLE_RUN`] by default.
    pub interval: (f64, f64),
}

impl ContextSubscription {
    /// Vehicles within `range` metres around vehicle `ego`, reporting `vars` for each.
    pub fn vehicles_around(ego: &str, range: f64, vars: &[u8]) -> Self {
        ContextSubscription {
            ego_domain: Domain::Vehicle,
            ego: ego.to_owned(),
            object_domain: Domain::Vehicle,
            range,
            vars: vars.to_vec(),
            interval: WHOLE_RUN,
        }
    }
}

#[derive(Debug, Clone)]
struct Slot {
    var: u8,
    ok: bool,
    value: Range<usize>,
}

#[derive(Debug, Clone)]
struct ObjectEntry {
    generation: u64,
    slots: Range<usize>,
}

#[derive(Debug, Clone)]
struct ContextObject {
    id: Range<usize>,
    slots: Range<usize>,
}

#[derive(Debug, Clone)]
struct ContextEntry {
    generation: u64,
    object_domain: Domain,
    objects: Range<usize>,
}

/// The subscription results of the last step (and of subscriptions made since).
#[derive(Debug, Default)]
pub struct SubscriptionStore {
    data: Vec<u8>,
    slots: Vec<Slot>,
    context_objects: Vec<ContextObject>,
    objects: HashMap<Domain, HashMap<String, ObjectEntry>>,
    contexts: HashMap<Domain, HashMap<String, ContextEntry>>,
    generation: u64,
    steps: u64,
}

impl SubscriptionStore {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// How many step replies have been stored.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The value of a subscribed variable: `Ok(None)` if the object or the variable is not
    /// subscribed (e.g. the vehicle arrived), `Err` if SUMO reported an error for it (e.g. the
    /// step after a `remove`) or sent bytes that do not decode as `T`.
    pub fn get<T: Decode>(&self, var: Var<T>, object: &str) -> Result<Option<T>, TraciError> {
        match self.object(var.domain, object) {
            Some(view) => view.get(var),
            None => Ok(None),
        }
    }

    /// One subscribed object, to read several of its variables with a single lookup.
    pub fn object(&self, domain: Domain, object: &str) -> Option<ObjectView<'_>> {
        let (id, entry) = self.objects.get(&domain)?.get_key_value(object)?;
        Some(ObjectView {
            store: self,
            id,
            slots: entry.slots.clone(),
        })
    }

    /// True if `object` of `domain` has a subscription block in the store.
    pub fn contains(&self, domain: Domain, object: &str) -> bool {
        self.objects
            .get(&domain)
            .is_some_and(|m| m.contains_key(object))
    }

    /// Ids of the subscribed objects of `domain` present in the store (arbitrary order).
    pub fn ids(&self, domain: Domain) -> impl Iterator<Item = &str> + '_ {
        self.objects
            .get(&domain)
            .into_iter()
            .flat_map(|m| m.keys().map(String::as_str))
    }

    /// The result of a context subscription around `ego` (of `ego_domain`).
    pub fn context(&self, ego_domain: Domain, ego: &str) -> Option<ContextView<'_>> {
        let entry = self.contexts.get(&ego_domain)?.get(ego)?;
        Some(ContextView {
            store: self,
            entry: entry.clone(),
        })
    }

    fn slot_value<T: Decode>(&self, slot: &Slot, object: &str) -> Result<T, TraciError> {
        let bytes = self
            .data
            .get(slot.value.clone())
            .ok_or_else(|| stale(object))?;
        if slot.ok {
            decode_exact::<T>(bytes).map_err(|e| {
                TraciError::protocol(
                    format!("subscribed {object:?} variable 0x{:02x}", slot.var),
                    e,
                )
            })
        } else {
            let message = decode_exact::<String>(bytes).unwrap_or_else(|e| e.to_string());
            Err(TraciError::SubscriptionVariable {
                object: object.to_owned(),
                var: slot.var,
                message,
            })
        }
    }

    /// Starts storing a new step reply: the previous step's blocks are dropped.
    pub(crate) fn begin_step(&mut self) {
        self.data.clear();
        self.slots.clear();
        self.context_objects.clear();
        self.generation += 1;
        self.steps += 1;
    }

    /// Ends a step reply: objects that got no block this step are gone (arrived, unsubscribed).
    pub(crate) fn end_step(&mut self) {
        let g = self.generation;
        for m in self.objects.values_mut() {
            m.retain(|_, e| e.generation == g);
        }
        for m in self.contexts.values_mut() {
            m.retain(|_, e| e.generation == g);
        }
    }

    /// Forgets everything (after a reply that could not be decoded).
    pub(crate) fn clear(&mut self) {
        self.begin_step();
        self.end_step();
    }

    /// Stores one subscription block (variable `0xe?` or context `0x9?`) of the reply.
    pub(crate) fn insert_block(&mut self, cmd: RawCommand<'_>) -> Result<(), WireError> {
        match cmd.id & 0xf0 {
            0xe0 => self.insert_variable_block(cmd),
            0x90 => self.insert_context_block(cmd),
            _ => Err(WireError::UnexpectedCommand {
                expected: "a subscription block",
                got: cmd.id,
            }),
        }
    }

    /// Reads `n` × (var, status, typed value) into slots; offsets are relative to `base`.
    fn read_slots(
        &mut self,
        r: &mut Reader<'_>,
        n: usize,
        base: usize,
    ) -> Result<Range<usize>, WireError> {
        let start = self.slots.len();
        for _ in 0..n {
            let var = r.u8()?;
            let ok = match r.u8()? {
                0x00 => true,
                0xff => false,
                value => {
                    return Err(WireError::Unknown {
                        what: "subscription variable status",
                        value,
                    })
                }
            };
            let begin = r.position();
            r.skip_value()?;
            self.slots.push(Slot {
                var,
                ok,
                value: base + begin..base + r.position(),
            });
        }
        Ok(start..self.slots.len())
    }

    fn insert_variable_block(&mut self, cmd: RawCommand<'_>) -> Result<(), WireError> {
        let domain = Domain::from_command_id(cmd.id)?;
        let base = self.data.len();
        let mut r = Reader::new(cmd.payload);
        let id = r.str()?;
        let n = r.u8()? as usize;
        let slots = self.read_slots(&mut r, n, base)?;
        r.finish("subscription block")?;
        self.data.extend_from_slice(cmd.payload);
        let entry = ObjectEntry {
            generation: self.generation,
            slots,
        };
        let map = self.objects.entry(domain).or_default();
        // Reuse the key's allocation when the object is already known (every step).
        match map.get_mut(id) {
            Some(e) => *e = entry,
            None => {
                map.insert(id.to_owned(), entry);
            }
        }
        Ok(())
    }

    fn insert_context_block(&mut self, cmd: RawCommand<'_>) -> Result<(), WireError> {
        let ego_domain = Domain::from_command_id(cmd.id)?;
        let base = self.data.len();
        let mut r = Reader::new(cmd.payload);
        let ego = r.str()?;
        let object_domain = Domain::from_command_id(r.u8()?)?;
        let n = r.u8()? as usize;
        let count = r.i32()?;
        if count < 0 {
            return Err(WireError::InvalidLength {
                what: "context object count",
                len: count.into(),
            });
        }
        let start = self.context_objects.len();
        for _ in 0..count {
            let id_begin = r.position() + 4;
            r.str()?;
            let id = base + id_begin..base + r.position();
            let slots = self.read_slots(&mut r, n, base)?;
            self.context_objects.push(ContextObject { id, slots });
        }
        r.finish("context subscription block")?;
        self.data.extend_from_slice(cmd.payload);
        let entry = ContextEntry {
            generation: self.generation,
            object_domain,
            objects: start..self.context_objects.len(),
        };
        let map = self.contexts.entry(ego_domain).or_default();
        match map.get_mut(ego) {
            Some(e) => *e = entry,
            None => {
                map.insert(ego.to_owned(), entry);
            }
        }
        Ok(())
    }
}

fn stale(object: &str) -> TraciError {
    TraciError::protocol(
        format!("subscription of {object:?}"),
        WireError::Malformed("stale subscription index".into()),
    )
}

/// The subscribed variables of one object.
#[derive(Debug, Clone)]
pub struct ObjectView<'s> {
    store: &'s SubscriptionStore,
    id: &'s str,
    slots: Range<usize>,
}

impl<'s> ObjectView<'s> {
    /// The value of `var` (`Ok(None)` if not subscribed); see [`SubscriptionStore::get`].
    pub fn get<T: Decode>(&self, var: Var<T>) -> Result<Option<T>, TraciError> {
        let slots = self.store.slots.get(self.slots.clone()).unwrap_or(&[]);
        match slots.iter().find(|s| s.var == var.id) {
            Some(slot) => self.store.slot_value(slot, self.id).map(Some),
            None => Ok(None),
        }
    }
    /// The value of `var`, an error if it is not subscribed.
    pub fn require<T: Decode>(&self, var: Var<T>) -> Result<T, TraciError> {
        self.get(var)?
            .ok_or_else(|| TraciError::SubscriptionVariable {
                object: self.id.to_owned(),
                var: var.id,
                message: "variable is not subscribed".into(),
            })
    }
}

/// The result of one context subscription: the objects inside the range this step.
#[derive(Debug, Clone)]
pub struct ContextView<'s> {
    store: &'s SubscriptionStore,
    entry: ContextEntry,
}

impl<'s> ContextView<'s> {
    /// Number of objects within the range.
    pub fn len(&self) -> usize {
        self.entry.objects.len()
    }
    /// True if no object is within the range.
    pub fn is_empty(&self) -> bool {
        self.entry.objects.is_empty()
    }
    /// Domain of the reported objects.
    pub fn object_domain(&self) -> Domain {
        self.entry.object_domain
    }
    fn entries(&self) -> &'s [ContextObject] {
        self.store
            .context_objects
            .get(self.entry.objects.clone())
            .unwrap_or(&[])
    }
    fn id_of(&self, o: &ContextObject) -> &'s str {
        self.store
            .data
            .get(o.id.clone())
            .and_then(|b| std::str::from_utf8(b).ok())
            .unwrap_or("")
    }
    /// Ids of the objects within the range, in SUMO's order.
    pub fn object_ids(&self) -> impl Iterator<Item = &'s str> + '_ {
        self.entries().iter().map(|o| self.id_of(o))
    }
    /// Variable `var` of `object` (`Ok(None)` if the object is not in range or not subscribed).
    pub fn get<T: Decode>(&self, var: Var<T>, object: &str) -> Result<Option<T>, TraciError> {
        if var.domain != self.entry.object_domain {
            return Ok(None);
        }
        let Some(o) = self.entries().iter().find(|o| self.id_of(o) == object) else {
            return Ok(None);
        };
        let slots = self.store.slots.get(o.slots.clone()).unwrap_or(&[]);
        match slots.iter().find(|s| s.var == var.id) {
            Some(slot) => self.store.slot_value(slot, object).map(Some),
            None => Ok(None),
        }
    }
}
