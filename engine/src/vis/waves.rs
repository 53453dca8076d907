//! The flow's schedule, shared by the 3D and the 2D flow: portals sorted by how much they might
//! see, cut into waves; within a wave every portal's flow is an independent job (a pure function
//! of the graph, its might and the results of earlier waves), run on the rayon pool; results
//! are kept in order, so the bytes do not depend on the thread count. Each job is given a step
//! cap; the whole flow a step budget checked between waves. A job over its cap, and every job
//! after the budget is spent, keeps its might (the portal flood's set: conservative, looser).

use rayon::prelude::*;

use super::BitSet;

/// How the flow reports progress, in [`weight`] units: `done(units)` as work finishes, and
/// `more(units)` when the work turns out larger than first counted (a put-off job).
#[derive(Clone, Copy)]
pub(crate) struct Ticks<'a> {
    pub done: &'a (dyn Fn(usize) + Sync),
    pub more: &'a (dyn Fn(usize) + Sync),
}

/// A put-off job's second run is counted, when it is put off, as this many times
/// [`DEFER_STEPS`] (at the rate the waves have done weight per step so far), besides its weight.
/// Measured: lq_lqdm13's 28 second runs took 5.99 M steps (5.3× each on average, the largest
/// alone 95×); at 4 its bar reads 91 % and "about 1 s left" at 6.7 s of 9.3 s (before: 99 % and
/// "about 0 s left" at 6.1 s of 10.4 s).
const SECOND_RUN_GUESS: u64 = 4;

/// Number of waves the portals are cut into.
const WAVES: usize = 64;

/// How much work the flow may do, in flow steps (recursive calls): `total` for the whole level,
/// at most `per_portal` for one portal. `u64::MAX` for no limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    pub total: u64,
    pub per_portal: u64,
}

impl Budget {
    /// No limit.
    pub const UNLIMITED: Budget = Budget { total: u64::MAX, per_portal: u64::MAX };

    /// A budget of `total` steps (0 = no limit), one twentieth of it at most for one portal.
    #[must_use]
    pub fn steps(total: u64) -> Budget {
        if total == 0 {
            Budget::UNLIMITED
        } else {
            Budget { total, per_portal: (total / 20).max(1) }
        }
    }
}

/// What one portal's flow returns: the clusters visible through it, the steps taken, and
/// whether it stopped at its cap (its set is then incomplete: the caller keeps the might).
pub(crate) struct JobResult {
    pub vis: BitSet,
    pub steps: u64,
    pub capped: bool,
}

/// What the whole flow did.
pub(crate) struct FlowResult {
    pub vis: Vec<BitSet>,
    pub steps: u64,
    /// Portals whose flow hit its cap.
    pub capped: usize,
    /// Portals not flowed because the total budget was spent first.
    pub unflowed: usize,
    /// Portals put off to the end.
    pub put_off: usize,
    /// The progress weight of the jobs finished so far (for the put-off jobs' guess).
    weight: usize,
}

/// The progress weight of a portal's flow: how many clusters it might see. Measured per wave (time done
/// against weight done, unbudgeted, 2 threads) on freedoom2 MAP12 and MAP28, id e1m1 and e3m5 and
/// lq_lqdm13, the linear weight strays at most 0.08-0.12 of the whole from the time (the square
/// it replaced 0.25-0.31: later portals finish sooner than their might promises, as the
/// earlier waves' exact sets bound them).
#[must_use]
pub(crate) fn weight(might: usize) -> usize {
    1 + might
}

/// The progress weight of a portal's flood: a share of its flow's as measured (`perf`, one
/// thread): the plan flood of freedoom2 MAP12 took 13 % of the time and the flow 53 %; the 3D
/// flood of id e1m1 3 % and the flow 85 %.
#[must_use]
pub(crate) fn flood_weight(might: usize, planar: bool) -> usize {
    weight(might) / if planar { 4 } else { 32 }
}

/// The progress weight of a portal's passages (its floods through each next portal, 3D only),
/// likewise: about 6 % of e1m1's time.
#[must_use]
pub(crate) fn passage_weight(might: usize, planar: bool) -> usize {
    if planar {
        0
    } else {
        weight(might) / 12
    }
}

/// A job that takes more steps than this in its wave is put off to the end (see [`run`]).
/// Measured on lq_lqdm13 unbudgeted, 2 threads: 250 k 15.3-16.2 s, 100 k 14.3-14.6 s, 40 k
/// 13.1-13.8 s, 15 k 14.2-16.3 s (more jobs put off, each started again from nothing), 5 k 24 s;
/// ew_retrojam1 loses: 3.2 s at 250 k, 3.8 s at 40 k.
pub(crate) const DEFER_STEPS: u64 = 40_000;

/// Run `job` for every portal in waves. `job(walker, done, portal, cap, seed)` is the per-portal
/// flow; `done` holds the results of earlier waves; `seed` is `None` in the waves, and for a
/// put-off job's second run what its first run reached (clusters it sees: the flow may start
/// from them). `tick.done(units)` reports progress ([`weight`] per portal); a job put off adds
/// its first run's steps and a guess at its second's ([`SECOND_RUN_GUESS`]) to both the work
/// done and the work to do, so the estimate does not read "done" while the second runs go on.
///
/// A job that runs past [`DEFER_STEPS`] in its wave stops there and is put off: until the end it
/// counts as done with its might (conservative), and after the last wave the put-off jobs run
/// again, in waves of their own (in the same order), now with every other portal's result to
/// prune with. Open maps have a few such portals whose paths fan out through clusters a tighter
/// might would exclude; at the end their neighbours (and the reverses of the portals they pass)
/// are all finished, which bounds them far better than the waves before theirs did. Whether a
/// job is put off depends only on its step count, so the bytes still do not depend on the
/// thread count.
pub(crate) fn run<W: Default + Send, J>(might: &[BitSet], budget: Budget, tick: Ticks, job: J) -> FlowResult
where
    J: Fn(&mut W, &[Option<BitSet>], u32, u64, Option<&BitSet>) -> JobResult + Sync,
{
    let n = might.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by_key(|&p| (might[p as usize].count(), p));
    let mut s = Schedule {
        might,
        budget,
        tick,
        job,
        done: vec![None; n],
        guess: vec![0; n],
        out: FlowResult { vis: Vec::new(), steps: 0, capped: 0, unflowed: 0, put_off: 0, weight: 0 },
        deferred: Vec::new(),
        walker: std::marker::PhantomData::<W>,
    };
    let wave = n.div_ceil(WAVES).max(1);
    for chunk in order.chunks(wave) {
        s.wave(chunk, None, DEFER_STEPS);
    }
    // The second runs: with no limit short of the cap, none is put off again. Largest might
    // first, so the longest tend to start first rather than last.
    let (again, seeds): (Vec<u32>, Vec<BitSet>) = std::mem::take(&mut s.deferred).into_iter().rev().unzip();
    s.out.put_off = again.len();
    for (chunk, seeds) in again.chunks(wave).zip(seeds.chunks(wave)) {
        s.wave(chunk, Some(seeds), u64::MAX);
    }
    let mut out = s.out;
    out.vis = s.done.into_iter().map(|v| v.unwrap_or_else(|| BitSet::new(0))).collect();
    out
}

/// What [`run`] keeps from wave to wave.
struct Schedule<'a, W, J> {
    might: &'a [BitSet],
    budget: Budget,
    tick: Ticks<'a>,
    job: J,
    /// The finished portals' sets (a put-off portal's might until its second run).
    done: Vec<Option<BitSet>>,
    /// The progress weight guessed for each put-off portal's second run.
    guess: Vec<usize>,
    out: FlowResult,
    /// The put-off portals and what their first runs reached.
    deferred: Vec<(u32, BitSet)>,
    walker: std::marker::PhantomData<W>,
}

impl<W: Default + Send, J> Schedule<'_, W, J>
where
    J: Fn(&mut W, &[Option<BitSet>], u32, u64, Option<&BitSet>) -> JobResult + Sync,
{
    /// One wave: every portal of `chunk` flowed against `done` (from `seeds`, in a second run), at
    /// most `defer` steps each before it is put off into `deferred` (its might stands in
    /// meanwhile).
    fn wave(&mut self, chunk: &[u32], seeds: Option<&[BitSet]>, defer: u64) {
        let (might, budget, tick) = (self.might, self.budget, self.tick);
        let out = &mut self.out;
        if out.steps >= budget.total {
            for &p in chunk {
                self.done[p as usize] = Some(might[p as usize].clone());
                (tick.done)(weight(might[p as usize].count()) + self.guess[p as usize]);
            }
            out.unflowed += chunk.len();
            return;
        }
        // Every job of the wave may use its share of what is left, so the total holds.
        let cap = budget.per_portal.min(((budget.total - out.steps) / chunk.len() as u64).max(1));
        let first = cap.min(defer);
        let results: Vec<JobResult> = {
            let (done, guess, job) = (&self.done[..], &self.guess[..], &self.job);
            chunk
                .par_iter()
                .enumerate()
                .map_init(W::default, |w, (i, &p)| {
                    let r = job(w, done, p, first, seeds.map(|s| &s[i]));
                    if !(r.capped && first < cap) {
                        (tick.done)(weight(might[p as usize].count()) + guess[p as usize]);
                    }
                    r
                })
                .collect()
        };
        for (&p, r) in chunk.iter().zip(results) {
            out.steps += r.steps;
            if r.capped && first < cap {
                // Its first run, and a guess at its second, in weight units at the waves' rate.
                let rate = out.weight as f64 / out.steps.max(1) as f64;
                let spent = (r.steps as f64 * rate) as usize;
                let second = ((SECOND_RUN_GUESS * DEFER_STEPS) as f64 * rate) as usize;
                (tick.more)(spent + second);
                (tick.done)(spent);
                self.guess[p as usize] = second;
                out.weight += spent;
                self.deferred.push((p, r.vis));
                self.done[p as usize] = Some(might[p as usize].clone());
            } else if r.capped {
                out.capped += 1;
                self.done[p as usize] = Some(might[p as usize].clone());
            } else {
                out.weight += weight(might[p as usize].count());
                self.done[p as usize] = Some(r.vis);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// The progress of a flow with put-off jobs ends exactly at its total: what a put-off job adds
    /// to the work to do (its first run, a guess at its second) is all done by the end.
    #[test]
    fn progress_with_put_off_jobs_ends_at_its_total() {
        let n = 200;
        let might: Vec<BitSet> = (0..n)
            .map(|p| {
                let mut b = BitSet::new(64);
                (0..(p % 64)).for_each(|c| b.insert(c));
                b
            })
            .collect();
        let total = AtomicUsize::new(might.iter().map(|m| weight(m.count())).sum());
        let first = total.load(Ordering::Relaxed);
        let done = AtomicUsize::new(0);
        let over = AtomicUsize::new(0);
        let tick_done = |u: usize| {
            let d = done.fetch_add(u, Ordering::Relaxed) + u;
            if d > total.load(Ordering::Relaxed) {
                over.fetch_add(1, Ordering::Relaxed);
            }
        };
        let tick_more = |u: usize| {
            total.fetch_add(u, Ordering::Relaxed);
        };
        let ticks = Ticks { done: &tick_done, more: &tick_more };
        // Every seventh portal runs long in its wave; in its second run it finishes.
        let r = run(&might, Budget::UNLIMITED, ticks, |_: &mut (), _, p, cap, seed| {
            if p % 7 == 0 && seed.is_none() {
                JobResult { vis: BitSet::new(64), steps: cap, capped: true }
            } else {
                JobResult { vis: might[p as usize].clone(), steps: 100, capped: false }
            }
        });
        assert_eq!(r.put_off, n.div_ceil(7));
        assert!(total.load(Ordering::Relaxed) > first, "the put-off jobs added nothing to the work");
        assert_eq!(done.load(Ordering::Relaxed), total.load(Ordering::Relaxed));
        assert_eq!(over.load(Ordering::Relaxed), 0, "the work done passed the total");
        assert!(r.vis.iter().zip(&might).all(|(v, m)| v == m));
    }
}
