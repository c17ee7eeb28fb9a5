package org.uast.modelhandler;

import java.io.PrintStream;
import java.nio.file.Path;
import java.util.HashMap;
import java.util.List;
import java.util.Map;
import java.util.Random;

/**
 * In-JVM throughput for bench/ocl_eval.py: samples per second over every flattened state, either with the
 * evaluator built once (the model handler; verdicts only, or verdicts and margins) or rebuilt, re-parsing the
 * constraints, for every sample (what the published toolset did). With margins, every sample is evaluated twice,
 * verdicts alone then with margins, each timed apart, so that the ratio is measured under the same load. Prints one JSON line. Samples are drawn from a seeded RNG around the published bounds.
 */
final class Bench {
    private Bench() {
    }

    static int run(ModelHandler h, List<Path> constraints, int samples, boolean rebuild, boolean margins, long seed,
            PrintStream out) {
        Random rng = new Random(seed);
        List<String> keys = List.copyOf(h.instances().keys());
        List<FlatMachine.FlatState> states = h.flat().states();
        int warmup = Math.min(2000, samples);
        ConstraintEvaluator evaluator = h.evaluator();
        for (int i = 0; i < warmup; i++) {
            Map<String, Double> s = sample(keys, rng);
            evaluator.evaluate(states.get(i % states.size()).name(), s);
            if (margins) {
                evaluator.evaluateMargins(states.get(i % states.size()).name(), s);
            }
        }
        List<OclDocument.Invariant> invariants = rebuild ? OclDocument.read(constraints) : List.of();
        List<Map<String, Double>> pool = new java.util.ArrayList<>();
        for (int i = 0; i < 1024; i++) {
            pool.add(sample(keys, rng));
        }
        Runtime rt = Runtime.getRuntime();
        long heapBefore = usedHeap(rt);
        long evaluations = 0;
        long nanos = 0;
        long verdictsNanos = 0;
        for (int i = 0; i < samples; i++) {
            Map<String, Double> s = pool.get(i % pool.size());
            String state = states.get(i % states.size()).name();
            long t0 = System.nanoTime();
            if (margins) {
                evaluator.evaluate(state, s);
                long t1 = System.nanoTime();
                verdictsNanos += t1 - t0;
                t0 = t1;
            }
            ConstraintEvaluator e = rebuild
                    ? new ConstraintEvaluator(h.model(), h.flat(), h.instances(), constraints, invariants)
                    : evaluator;
            ConstraintEvaluator.Result r = margins ? e.evaluateMargins(state, s).verdicts() : e.evaluate(state, s);
            nanos += System.nanoTime() - t0;
            evaluations += r.failed().size() + r.undefined().size() + applicable(e, state, r);
        }
        double seconds = nanos / 1e9;
        long heapAfter = usedHeap(rt);
        out.println(String.format(java.util.Locale.ROOT,
                "{\"mode\":\"%s\",\"samples\":%d,\"seconds\":%.3f,\"samples_per_s\":%.1f,\"us_per_constraint\":%.3f,"
                        + "\"constraints\":%d,\"evaluations\":%d,\"heap_before_mb\":%.1f,\"heap_after_mb\":%.1f,"
                        + "\"verdicts_alone_seconds\":%.3f}",
                rebuild ? "rebuild" : margins ? "parsed-once+margins" : "parsed-once", samples, seconds, samples / seconds,
                seconds * 1e6 / Math.max(1, evaluations), evaluator.constraints().size(), evaluations,
                heapBefore / 1048576.0, heapAfter / 1048576.0, verdictsNanos / 1e9));
        return 0;
    }

    /** Constraints evaluated for a sample in {@code state}: those that passed are not in the result. */
    private static int applicable(ConstraintEvaluator e, String state, ConstraintEvaluator.Result r) {
        int n = 0;
        for (ConstraintEvaluator.Compiled c : e.constraints()) {
            if (c.states().isEmpty() || c.states().contains(state)) {
                n++;
            }
        }
        return n - r.failed().size() - r.undefined().size();
    }

    private static Map<String, Double> sample(List<String> keys, Random rng) {
        Map<String, Double> s = new HashMap<>();
        for (String k : keys) {
            s.put(k, rng.nextInt(8) == 0 ? rng.nextInt(200) - 50 : rng.nextDouble() * 40 - 5);
        }
        return s;
    }

    private static long usedHeap(Runtime rt) {
        for (int i = 0; i < 3; i++) {
            System.gc();
        }
        return rt.totalMemory() - rt.freeMemory();
    }
}
