//! The in-house TraCI client: SUMO runs as a child process on loopback and is driven over
//! TCP with batched messages, so one simulation step costs one round trip.
//!
//! Layers, bottom up: [`codec`] (pure bytes, no I/O), [`constants`], [`connection`] (framed
//! request/reply over TCP), [`launch`] (the SUMO child process), [`batch`] (many commands in
//! one message, typed results in order), [`subscription`] (the per-step store), the domain
//! modules ([`simulation`], [`vehicle`], [`route`], [`lane`], [`gui`]) and [`client`], which
//! ties them together. [`blocking`] wraps the async client for synchronous callers.
//!
//! ```no_run
//! # async fn demo() -> Result<(), traco_sumo::traci::TraciError> {
//! use traco_sumo::traci::{simulation, vehicle, Batch, LaunchOptions, TraciClient};
//! let mut client = TraciClient::launch(&LaunchOptions::new(["-n", "net.xml", "--step-length", "0.1"])).await?;
//! client.route_add("r0", &["A0B0"]).await?;
//! let mut batch = Batch::new();
//! batch.vehicle_add("v0", &vehicle::VehicleSpec::on_route("r0"));
//! batch.simulation_subscribe(&[simulation::DEPARTED_IDS.id]);
//! batch.simulation_step();
//! client.execute(&mut batch).await?.check()?;
//! let departed = client.subscriptions().get(simulation::DEPARTED_IDS, "")?;
//! client.close().await
//! # }
//! ```

pub mod batch;
pub mod blocking;
pub mod client;
pub mod codec;
pub mod connection;
pub mod constants;
pub mod error;
pub mod gui;
pub mod lane;
pub mod launch;
pub mod netns;
pub mod route;
pub mod simulation;
pub mod subscription;
pub mod variable;
pub mod vehicle;

pub use batch::{Batch, BatchReply, Handle, ServerVersion};
pub use blocking::BlockingClient;
pub use client::TraciClient;
pub use codec::{Color, LonLat, Polygon, Position2D, Position3D, RoadMapPosition, Value};
pub use constants::{Domain, INVALID_DOUBLE, INVALID_INT};
pub use error::{TraciError, WireError};
pub use launch::{Isolation, LaunchOptions, SumoProcess};
pub use subscription::{ContextSubscription, ContextView, ObjectView, SubscriptionStore};
pub use variable::Var;
pub use vehicle::{MoveToXY, RemoveReason, VehicleSpec};
