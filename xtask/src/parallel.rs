//! Independent pieces of work spread over the machine's cores.
//!
//! The book's pages are checked, and its chapters processed, one piece per
//! page or chapter. The pieces differ in size by a factor of ten (the
//! print page holds every chapter; the chapters range from a page to a
//! dozen), so they are handed out largest first,
//! each to the thread with the least work so far (the LPT rule, within
//! 4/3 of the best split).

/// `work` of every item, in the items' order, computed on as many threads as
/// the machine has cores; `size` estimates an item's work.
pub fn map<T: Sync, R: Send>(
    items: &[T],
    size: impl Fn(&T) -> usize,
    work: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if threads <= 1 {
        return items.iter().map(work).collect();
    }
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(size(&items[i])));
    let mut shares: Vec<(usize, Vec<usize>)> = vec![(0, Vec::new()); threads];
    for i in order {
        let least = shares
            .iter_mut()
            .min_by_key(|s| s.0)
            .expect("one thread at least");
        least.0 += size(&items[i]);
        least.1.push(i);
    }
    let work = &work;
    let mut done: Vec<(usize, R)> = std::thread::scope(|scope| {
        let handles: Vec<_> = shares
            .into_iter()
            .map(|(_, share)| {
                scope.spawn(move || {
                    share
                        .into_iter()
                        .map(|i| (i, work(&items[i])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_item_is_worked_once_and_the_results_keep_their_order() {
        let items: Vec<usize> = (0..37).map(|i| (i * 7919) % 101).collect();
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let out = super::map(
            &items,
            |&x| x,
            |&x| {
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                x * 2
            },
        );
        assert_eq!(out, items.iter().map(|x| x * 2).collect::<Vec<_>>());
        assert_eq!(calls.into_inner(), items.len());
        assert!(super::map(&[] as &[usize], |&x| x, |&x| x).is_empty());
    }
}
