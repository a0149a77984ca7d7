//! The in-process all-to-all of N rank threads, for the parallel engines' tests: what
//! demPimpleFoam's `erodemEngine::exchange` does with Pstream, here with a mailbox and a
//! barrier (`mail[from][to]`).

use std::sync::{Arc, Barrier, Mutex};

use erodem::coupled::parallel::Exchange;

pub struct Hub {
    pub n: usize,
    barrier: Barrier,
    mail: Mutex<Vec<Vec<Vec<u8>>>>,
}

impl Hub {
    pub fn new(n: usize) -> Arc<Hub> {
        Arc::new(Hub { n, barrier: Barrier::new(n), mail: Mutex::new(vec![Vec::new(); n]) })
    }

    /// One collective all-to-all: `outgoing[k]` of `rank` arrives at rank k; returns what
    /// every rank sent `rank`, by sender. Every rank must call it.
    pub fn swap(&self, rank: usize, outgoing: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        self.mail.lock().unwrap()[rank] = outgoing;
        self.barrier.wait();
        let recv = (0..self.n).map(|r| self.mail.lock().unwrap()[r][rank].clone()).collect();
        self.barrier.wait();
        recv
    }
}

/// A rank's [`Exchange`] through the hub.
pub struct HubExchange {
    pub hub: Arc<Hub>,
    pub rank: usize,
}

impl Exchange for HubExchange {
    fn all_to_all(&mut self, send: &[&[u8]]) -> Result<Vec<Vec<u8>>, String> {
        if send.len() != self.hub.n {
            return Err(format!("{} buffers for {} ranks", send.len(), self.hub.n));
        }
        Ok(self.hub.swap(self.rank, send.iter().map(|b| b.to_vec()).collect()))
    }
}
