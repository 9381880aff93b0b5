//! Many TraCI commands in one message, with typed results in order.
//!
//! ```no_run
//! # async fn demo(client: &mut traco_sumo::traci::TraciClient) -> Result<(), traco_sumo::traci::TraciError> {
//! use traco_sumo::traci::Batch;
//! let mut batch = Batch::new();
//! let speed = batch.vehicle_speed("v0");
//! batch.vehicle_set_acceleration("v0", 0.5, 0.1);
//! batch.simulation_step();
//! let reply = client.execute(&mut batch).await?;
//! let v: f64 = reply.get(speed)?;
//! reply.check()?; // the first failed command, if any, with its index and name
//! # Ok(()) }
//! ```
//!
//! SUMO executes every command of a message even when one fails, so the whole reply is
//! parsed and each command gets its own outcome. simulationStep is deferred by SUMO to the
//! end of the message; the batch therefore only accepts it as the last command.

use super::codec::{
    begin_message, decode_exact, finish_message, split_message, write_command, Decode, Reader,
    Status, WireWrite,
};
use super::constants::{cmd, command_name, Domain, ResultCode};
use super::error::{TraciError, WireError};
use super::subscription::{ContextSubscription, SubscriptionStore, WHOLE_RUN};
use super::variable::Var;
use std::marker::PhantomData;
use std::ops::Range;

/// A typed ticket for one command's result in a [`BatchReply`].
pub struct Handle<T> {
    index: usize,
    _type: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    /// Position of the command in its batch.
    pub fn index(&self) -> usize {
        self.index
    }
}
impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Handle<T> {}
impl<T> std::fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Handle(#{})", self.index)
    }
}

/// What follows a command's status in the reply.
#[derive(Debug, Clone, Copy)]
enum Expect {
    StatusOnly,
    Value { response: u8, var: u8 },
    Subscription { response: u8 },
    Version,
    Step,
}

#[derive(Debug, Clone)]
struct Entry {
    cmd: u8,
    var: Option<u8>,
    object: Range<usize>,
    expect: Expect,
}

#[derive(Debug, Clone)]
struct Outcome {
    result: ResultCode,
    description: Range<usize>,
    value: Option<Range<usize>>,
}

/// The server's answer to getVersion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerVersion {
    /// TraCI API version (20 for SUMO 1.15).
    pub api: i32,
    /// Server description, e.g. "SUMO 1.15.0".
    pub server: String,
}

/// getVersion's result is untyped: raw i32 + raw string.
impl Decode for ServerVersion {
    fn decode(r: &mut Reader<'_>) -> Result<Self, WireError> {
        Ok(ServerVersion {
            api: r.i32()?,
            server: r.str()?.to_owned(),
        })
    }
}

/// A message under construction: queue commands, send with
/// [`TraciClient::execute`](super::TraciClient::execute), read typed results from the
/// [`BatchReply`]. Reuse one batch across steps ([`Batch::clear`]) to avoid allocations.
#[derive(Debug)]
pub struct Batch {
    buf: Vec<u8>,
    entries: Vec<Entry>,
    objects: String,
    step_index: Option<usize>,
    misuse: Option<String>,
    reply: Vec<u8>,
    outcomes: Vec<Outcome>,
}

impl Default for Batch {
    fn default() -> Self {
        Self::new()
    }
}

impl Batch {
    /// An empty batch.
    pub fn new() -> Self {
        let mut buf = Vec::with_capacity(4096);
        begin_message(&mut buf);
        Batch {
            buf,
            entries: Vec::new(),
            objects: String::new(),
            step_index: None,
            misuse: None,
            reply: Vec::with_capacity(4096),
            outcomes: Vec::new(),
        }
    }

    /// Empties the batch, keeping its buffers.
    pub fn clear(&mut self) {
        self.buf.clear();
        begin_message(&mut self.buf);
        self.entries.clear();
        self.objects.clear();
        self.step_index = None;
        self.misuse = None;
        self.outcomes.clear();
    }

    /// Number of queued commands.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// True if no command is queued.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    /// True if the batch ends with simulationStep.
    pub fn has_step(&self) -> bool {
        self.step_index.is_some()
    }
    /// The encoded message as it will be sent (length filled in by `execute`).
    pub fn message(&self) -> &[u8] {
        &self.buf
    }

    fn push(
        &mut self,
        cmd_id: u8,
        var: Option<u8>,
        object: &str,
        expect: Expect,
        body: impl FnOnce(&mut Vec<u8>),
    ) -> usize {
        let index = self.entries.len();
        if let (Some(step), None) = (self.step_index, &self.misuse) {
            self.misuse = Some(format!(
                "command #{index} ({}) comes after simulationStep (#{step}); simulationStep must be the last command of a batch",
                command_name(cmd_id, var)
            ));
        }
        write_command(&mut self.buf, cmd_id, body);
        let start = self.objects.len();
        self.objects.push_str(object);
        self.entries.push(Entry {
            cmd: cmd_id,
            var,
            object: start..self.objects.len(),
            expect,
        });
        index
    }

    fn handle<T>(index: usize) -> Handle<T> {
        Handle {
            index,
            _type: PhantomData,
        }
    }

    /// Reads variable `var` of `object` (use "" for the simulation domain).
    pub fn get<T: Decode>(&mut self, var: Var<T>, object: &str) -> Handle<T> {
        self.get_with(var, object, |_| {})
    }

    /// Reads a variable that takes a parameter; `param` writes the typed parameter.
    pub fn get_with<T: Decode>(
        &mut self,
        var: Var<T>,
        object: &str,
        param: impl FnOnce(&mut Vec<u8>),
    ) -> Handle<T> {
        let expect = Expect::Value {
            response: var.domain.get_response(),
            var: var.id,
        };
        let i = self.push(var.domain.get_cmd(), Some(var.id), object, expect, |b| {
            b.put_u8(var.id);
            b.put_str(object);
            param(b);
        });
        Self::handle(i)
    }

    /// Sets variable `var` of `object`; `value` writes the typed value.
    pub fn set(
        &mut self,
        domain: Domain,
        var: u8,
        object: &str,
        value: impl FnOnce(&mut Vec<u8>),
    ) -> Handle<()> {
        let i = self.push(
            domain.set_cmd(),
            Some(var),
            object,
            Expect::StatusOnly,
            |b| {
                b.put_u8(var);
                b.put_str(object);
                value(b);
            },
        );
        Self::handle(i)
    }

    /// Subscribes to variables `vars` of `object` for the whole run. The values arrive in the
    /// client's [`SubscriptionStore`] now and after every step. An empty `vars` unsubscribes.
    pub fn subscribe(&mut self, domain: Domain, object: &str, vars: &[u8]) -> Handle<()> {
        self.subscribe_during(domain, object, vars, WHOLE_RUN)
    }

    /// Like [`Batch::subscribe`] for the time interval `(begin, end)` in seconds.
    pub fn subscribe_during(
        &mut self,
        domain: Domain,
        object: &str,
        vars: &[u8],
        (begin, end): (f64, f64),
    ) -> Handle<()> {
        let expect = Expect::Subscription {
            response: domain.subscribe_response(),
        };
        let i = self.push(domain.subscribe_cmd(), None, object, expect, |b| {
            b.put_f64(begin);
            b.put_f64(end);
            b.put_str(object);
            b.put_u8(vars.len().min(255) as u8);
            for &v in vars.iter().take(255) {
                b.put_u8(v);
            }
        });
        Self::handle(i)
    }

    /// Ends the variable subscription of `object`.
    pub fn unsubscribe(&mut self, domain: Domain, object: &str) -> Handle<()> {
        self.subscribe(domain, object, &[])
    }

    /// Adds a context subscription (e.g. vehicles within a radius of a vehicle).
    pub fn subscribe_context(&mut self, sub: &ContextSubscription) -> Handle<()> {
        let expect = Expect::Subscription {
            response: sub.ego_domain.context_response(),
        };
        let i = self.push(sub.ego_domain.context_cmd(), None, &sub.ego, expect, |b| {
            b.put_f64(sub.interval.0);
            b.put_f64(sub.interval.1);
            b.put_str(&sub.ego);
            b.put_u8(sub.object_domain.get_cmd());
            b.put_f64(sub.range);
            b.put_u8(sub.vars.len().min(255) as u8);
            for &v in sub.vars.iter().take(255) {
                b.put_u8(v);
            }
        });
        Self::handle(i)
    }

    /// Asks for the server's TraCI API version.
    pub fn get_version(&mut self) -> Handle<ServerVersion> {
        Self::handle(self.push(cmd::GET_VERSION, None, "", Expect::Version, |_| {}))
    }

    /// Restarts the simulation in the same SUMO process with `args` (SUMO's command line
    /// without the binary and `--remote-port`): TraCI's load (0x01). Much faster than a new
    /// process (about 10 ms for the scenario nets); subscriptions and vehicles are gone after it.
    pub fn load<S: AsRef<str>>(&mut self, args: &[S]) -> Handle<()> {
        Self::handle(self.push(cmd::LOAD, None, "", Expect::StatusOnly, |b| {
            b.put_typed_string_list(args)
        }))
    }

    /// Sets the client order for runs with several clients (`--num-clients`).
    pub fn set_order(&mut self, order: i32) -> Handle<()> {
        Self::handle(
            self.push(cmd::SET_ORDER, None, "", Expect::StatusOnly, |b| {
                b.put_i32(order)
            }),
        )
    }

    /// Advances the simulation by one step. Must be the last command of the batch; the
    /// subscription results of the new step land in the client's store.
    pub fn simulation_step(&mut self) -> Handle<()> {
        self.simulation_step_to(0.0)
    }

    /// Advances the simulation up to `target_time` seconds (0 = exactly one step).
    pub fn simulation_step_to(&mut self, target_time: f64) -> Handle<()> {
        let i = self.push(cmd::SIMULATION_STEP, None, "", Expect::Step, |b| {
            b.put_f64(target_time)
        });
        self.step_index.get_or_insert(i);
        Self::handle(i)
    }

    /// Checks the batch rules and fills in the message length; returns the bytes to send and
    /// the buffer for the reply.
    pub(crate) fn prepare(&mut self) -> Result<(&[u8], &mut Vec<u8>), TraciError> {
        if let Some(m) = &self.misuse {
            return Err(TraciError::InvalidBatch(m.clone()));
        }
        if self.entries.is_empty() {
            return Err(TraciError::InvalidBatch("the batch is empty".into()));
        }
        finish_message(&mut self.buf, 0).map_err(|e| TraciError::protocol("request", e))?;
        self.outcomes.clear();
        Ok((&self.buf, &mut self.reply))
    }

    /// Human name of command `index`, e.g. "get vehicle SPEED (0x40) for \"v0\"".
    pub fn describe(&self, index: usize) -> String {
        match self.entries.get(index) {
            Some(e) => {
                let name = command_name(e.cmd, e.var);
                let object = self.objects.get(e.object.clone()).unwrap_or("");
                if object.is_empty() {
                    name
                } else {
                    format!("{name} for {object:?}")
                }
            }
            None => format!("command #{index} (not in this batch)"),
        }
    }

    /// Decodes `reply` (a whole reply message, as SUMO would send it to this batch) without
    /// any I/O: the codec entry point used by tests and the fuzz target. Subscription blocks
    /// go to `store`.
    pub fn decode_reply(
        &mut self,
        reply: &[u8],
        store: &mut SubscriptionStore,
    ) -> Result<BatchReply<'_>, TraciError> {
        self.reply.clear();
        self.reply.extend_from_slice(reply);
        self.parse_reply(store)?;
        Ok(BatchReply::new(self))
    }

    /// Parses the reply (already in `self.reply`) and stores subscription blocks in `store`.
    pub(crate) fn parse_reply(&mut self, store: &mut SubscriptionStore) -> Result<(), TraciError> {
        self.outcomes.clear();
        let result = self.parse_inner(store);
        if result.is_err() {
            self.outcomes.clear();
            store.clear();
        }
        result
    }

    fn parse_inner(&mut self, store: &mut SubscriptionStore) -> Result<(), TraciError> {
        let reply = &self.reply[..];
        let (_, total) =
            split_message(reply).map_err(|e| TraciError::protocol("reply framing", e))?;
        if total != reply.len() {
            return Err(TraciError::protocol(
                "reply framing",
                WireError::TrailingBytes {
                    what: "reply message",
                    count: reply.len() - total,
                },
            ));
        }
        let mut r = Reader::new(reply);
        r.bytes(4)
            .map_err(|e| TraciError::protocol("reply framing", e))?;
        for (index, e) in self.entries.iter().enumerate() {
            let ctx = |source: WireError| {
                let name = command_name(e.cmd, e.var);
                TraciError::protocol(format!("reply to command #{index}, {name}"), source)
            };
            let status_cmd = r.command().map_err(ctx)?;
            if status_cmd.id != e.cmd {
                return Err(ctx(WireError::UnexpectedCommand {
                    expected: "the status of the next command",
                    got: status_cmd.id,
                }));
            }
            let status = Status::decode(status_cmd).map_err(ctx)?;
            let description = span(reply, status.description.as_bytes());
            let ok = status.result == ResultCode::Ok;
            let mut value = None;
            match e.expect {
                Expect::StatusOnly => {}
                Expect::Value { response, var } => {
                    // Peek, not the status, decides whether a result follows.
                    if r.peek_command_id() == Some(response) {
                        let c = r.command().map_err(ctx)?;
                        let mut p = Reader::new(c.payload);
                        let got = p.u8().map_err(ctx)?;
                        if got != var {
                            return Err(ctx(WireError::Malformed(format!(
                                "result for variable 0x{got:02x}, asked for 0x{var:02x}"
                            ))));
                        }
                        p.str().map_err(ctx)?;
                        let start = span(reply, c.payload).start + p.position();
                        value = Some(start..start + p.remaining());
                    }
                }
                Expect::Subscription { response } => {
                    // A failed subscribe is still followed by a block (with per-variable errors).
                    if r.peek_command_id() == Some(response) {
                        store.insert_block(r.command().map_err(ctx)?).map_err(ctx)?;
                    }
                }
                Expect::Version => {
                    if ok {
                        let c = r.command().map_err(ctx)?;
                        if c.id != cmd::GET_VERSION {
                            return Err(ctx(WireError::UnexpectedCommand {
                                expected: "the getVersion result",
                                got: c.id,
                            }));
                        }
                        value = Some(span(reply, c.payload));
                    }
                }
                Expect::Step => {
                    if ok {
                        store.begin_step();
                        let n = r.i32().map_err(ctx)?;
                        for _ in 0..n.max(0) {
                            store.insert_block(r.command().map_err(ctx)?).map_err(ctx)?;
                        }
                        store.end_step();
                    }
                }
            }
            self.outcomes.push(Outcome {
                result: status.result,
                description,
                value,
            });
        }
        r.finish("the last command's reply")
            .map_err(|e| TraciError::protocol("reply", e))
    }
}

/// The byte range of `part` (a sub-slice of `whole`) within `whole`.
fn span(whole: &[u8], part: &[u8]) -> Range<usize> {
    let start = (part.as_ptr() as usize).saturating_sub(whole.as_ptr() as usize);
    start..start + part.len()
}

/// The typed results of an executed [`Batch`].
#[derive(Debug, Clone, Copy)]
pub struct BatchReply<'b> {
    batch: &'b Batch,
}

impl<'b> BatchReply<'b> {
    pub(crate) fn new(batch: &'b Batch) -> Self {
        BatchReply { batch }
    }

    /// The result of one command, decoded; an error names the command and carries SUMO's
    /// message if SUMO rejected it.
    pub fn get<T: Decode>(&self, handle: Handle<T>) -> Result<T, TraciError> {
        let index = handle.index;
        let outcome = self.outcome(index)?;
        match &outcome.value {
            Some(range) => {
                let bytes = self.batch.reply.get(range.clone()).unwrap_or(&[]);
                decode_exact::<T>(bytes).map_err(|e| {
                    TraciError::protocol(
                        format!("result of command #{index}, {}", self.batch.describe(index)),
                        e,
                    )
                })
            }
            None => match self.batch.entries[index].expect {
                Expect::Value { .. } | Expect::Version => Err(TraciError::NoResult {
                    index,
                    command: self.batch.describe(index),
                }),
                _ => decode_exact::<T>(&[]).map_err(|e| TraciError::protocol("unit result", e)),
            },
        }
    }

    fn outcome(&self, index: usize) -> Result<&'b Outcome, TraciError> {
        let outcome = self
            .batch
            .outcomes
            .get(index)
            .ok_or_else(|| TraciError::NoResult {
                index,
                command: self.batch.describe(index),
            })?;
        if outcome.result != ResultCode::Ok {
            let message = std::str::from_utf8(
                self.batch
                    .reply
                    .get(outcome.description.clone())
                    .unwrap_or(&[]),
            )
            .unwrap_or("")
            .to_owned();
            let message = match outcome.result {
                ResultCode::NotImplemented => format!("not implemented: {message}"),
                _ => message,
            };
            return Err(TraciError::CommandFailed {
                index,
                command: self.batch.describe(index),
                message,
            });
        }
        Ok(outcome)
    }

    /// Number of commands answered.
    pub fn len(&self) -> usize {
        self.batch.outcomes.len()
    }
    /// True if the batch was empty.
    pub fn is_empty(&self) -> bool {
        self.batch.outcomes.is_empty()
    }
    /// The error of command `index`, if it failed.
    pub fn error(&self, index: usize) -> Option<TraciError> {
        self.outcome(index).err()
    }
    /// Every failed command, in order.
    pub fn errors(&self) -> impl Iterator<Item = TraciError> + '_ {
        (0..self.len()).filter_map(|i| self.error(i))
    }
    /// `Err` with the first failed command, if any.
    pub fn check(&self) -> Result<(), TraciError> {
        match self.errors().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
