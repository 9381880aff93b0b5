//! A blocking wrapper around [`TraciClient`] on its own current-thread tokio runtime.

use super::batch::{Batch, BatchReply};
use super::client::TraciClient;
use super::codec::Decode;
use super::error::TraciError;
use super::launch::LaunchOptions;
use super::variable::Var;
use std::future::Future;

/// A [`TraciClient`] driven synchronously. Do not use it inside another tokio runtime;
/// there, use the async client directly.
#[derive(Debug)]
pub struct BlockingClient {
    runtime: tokio::runtime::Runtime,
    client: TraciClient,
}

impl BlockingClient {
    /// Launches SUMO and connects, like [`TraciClient::launch`].
    pub fn launch(options: &LaunchOptions) -> Result<BlockingClient, TraciError> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| TraciError::Launch {
                binary: options.resolved_binary().display().to_string(),
                message: format!("tokio runtime: {e}"),
                stderr_tail: String::new(),
            })?;
        let client = runtime.block_on(TraciClient::launch(options))?;
        Ok(BlockingClient { runtime, client })
    }

    /// Sends a batch, like [`TraciClient::execute`].
    pub fn execute<'b>(&mut self, batch: &'b mut Batch) -> Result<BatchReply<'b>, TraciError> {
        self.runtime.block_on(self.client.execute(batch))
    }

    /// Reads one variable.
    pub fn get<T: Decode>(&mut self, var: Var<T>, object: &str) -> Result<T, TraciError> {
        self.runtime.block_on(self.client.get(var, object))
    }

    /// Runs any async client method: `blocking.run(|c| c.vehicle_speed("v0"))`.
    pub fn run<'c, F: Future + 'c>(
        &'c mut self,
        f: impl FnOnce(&'c mut TraciClient) -> F,
    ) -> F::Output {
        self.runtime.block_on(f(&mut self.client))
    }

    /// The async client (e.g. for [`TraciClient::subscriptions`]).
    pub fn client(&mut self) -> &mut TraciClient {
        &mut self.client
    }

    /// Closes the session and stops SUMO.
    pub fn close(self) -> Result<(), TraciError> {
        let BlockingClient { runtime, client } = self;
        runtime.block_on(client.close())
    }
}
