package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;
import static org.junit.jupiter.api.Assertions.assertNotNull;
import static org.junit.jupiter.api.Assertions.assertNull;
import static org.junit.jupiter.api.Assertions.assertTrue;

import java.io.ByteArrayOutputStream;
import java.io.IOException;
import java.io.PrintStream;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.List;
import java.util.Map;
import java.util.Random;

import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;
import org.junit.jupiter.params.ParameterizedTest;
import org.junit.jupiter.params.provider.MethodSource;

/**
 * Quantitative OCL: the margin's sign is the Boolean verdict wherever both are defined (over the truth tables of
 * the 48 published constraints and over seeded random samples), undefined stays undefined, and the values are the
 * documented distances, hand-computed here.
 */
class MarginsTest {
    private static final double TOL = 1e-12;

    @TempDir
    Path dir;

    /** Verdicts as the Boolean path gives them, margins signed alike, null exactly where undefined. */
    private static ConstraintEvaluator.MarginResult assertAgrees(ConstraintEvaluator e, String state, Map<String, Double> s) {
        ConstraintEvaluator.Result plain = e.evaluate(state, s);
        ConstraintEvaluator.MarginResult m = e.evaluateMargins(state, s);
        assertEquals(plain.failed(), m.verdicts().failed(), () -> state + " " + s);
        assertEquals(plain.undefined(), m.verdicts().undefined(), () -> state + " " + s);
        int applicable = 0;
        for (ConstraintEvaluator.Compiled c : e.constraints()) {
            if (!c.states().isEmpty() && !c.states().contains(e.state(state).name())) {
                assertTrue(!m.margins().containsKey(c.id()), () -> c.id() + " does not apply in " + state);
                continue;
            }
            applicable++;
            assertTrue(m.margins().containsKey(c.id()), () -> c.id() + " applies in " + state);
            Double margin = m.margins().get(c.id());
            String why = c.id() + " in " + state + " on " + s + ": margin " + margin;
            if (plain.undefined().contains(c.id())) {
                assertNull(margin, why);
            } else {
                assertNotNull(margin, why);
                assertEquals(plain.failed().contains(c.id()), margin < 0, why);
                assertTrue(margin != 0 && !margin.isNaN(), why);
            }
        }
        assertEquals(applicable, m.margins().size());
        return m;
    }

    @ParameterizedTest(name = "{0} {1} {2} -> violated={3}")
    @MethodSource("org.uast.modelhandler.TruthTableTest#cases")
    void shouldSignEveryMarginByItsVerdictOnTheTruthTables(TruthTableTest.Row row, String variant, double value, boolean violated) {
        ConstraintEvaluator e = Published.handler().evaluator();
        Map<String, Double> s = Published.nominal();
        s.put(row.key(), value);
        String state = row.state() == null ? "Climb_TurningLeft" : row.state();
        ConstraintEvaluator.MarginResult m = assertAgrees(e, state, s);
        assertEquals(violated, m.margins().get(row.id()) < 0, () -> row.id() + " " + variant + ": " + m);
        assertAgrees(e, "Disarmed", s);
    }

    /** The project's constraints guard their bounds with {@code implies} (the published ones use none). */
    @ParameterizedTest(name = "{0} {1} {2} -> violated={3}")
    @MethodSource("org.uast.modelhandler.ProjectTruthTableTest#cases")
    void shouldSignEveryMarginByItsVerdictOnTheProjectTruthTables(ProjectTruthTableTest.Row row, String variant,
            double value, boolean violated) {
        ConstraintEvaluator e = ProjectTruthTableTest.evaluator();
        Map<String, Double> s = ProjectTruthTableTest.nominal();
        s.put(row.key(), value);
        String state = row.state() == null ? "Climb_TurningLeft" : row.state();
        ConstraintEvaluator.MarginResult m = assertAgrees(e, state, s);
        assertEquals(violated, m.margins().get(row.id()) < 0, () -> row.id() + " " + variant + ": " + m);
        if (row.elsewhere() != null) {
            assertAgrees(e, row.elsewhere(), s);
        }
    }

    @Test
    void shouldSignEveryMarginByItsVerdictOnSeededRandomSamples() {
        ConstraintEvaluator e = Published.handler().evaluator();
        List<String> keys = List.copyOf(Published.nominal().keySet());
        List<String> states = Published.handler().flat().states().stream().map(FlatMachine.FlatState::name).toList();
        Random rng = new Random(20261215L);
        int violated = 0;
        int undefined = 0;
        for (int i = 0; i < 3000; i++) {
            Map<String, Double> s = new HashMap<>();
            for (String k : keys) {
                int kind = rng.nextInt(10);
                if (kind == 0) {
                    continue; // missing: undefined
                }
                // Integers often land exactly on a bound (0, 5, 10, 30, 100, ...), reals near them.
                s.put(k, kind < 4 ? (double) (rng.nextInt(141) - 35) : rng.nextDouble() * 140 - 35);
            }
            ConstraintEvaluator.MarginResult m = assertAgrees(e, states.get(rng.nextInt(states.size())), s);
            violated += m.verdicts().failed().size();
            undefined += m.verdicts().undefined().size();
        }
        assertTrue(violated > 1000 && undefined > 1000, "the samples exercise both: " + violated + " / " + undefined);
    }

    @Test
    void shouldDivideEachDistanceByTheSpanOfItsKeysBounds() {
        ConstraintEvaluator e = Published.handler().evaluator();
        Map<String, Double> scales = e.marginScales();
        assertEquals(100.0, scales.get("UAV.airspeed"));
        assertEquals(60.0, scales.get("Attitude.roll"), "bounds -30, 0, 5, 30");
        assertEquals(990.0, scales.get("LocationGlobalRelative.altitude_AGL"), "bounds 10, 100, 1000");
        assertEquals(10.0, scales.get("Battery.level"), "one bound: its magnitude");
        assertEquals(1.0, scales.get("Location.latitude"), "one bound, 0: unit scale");
        Map<String, Double> s = Published.nominal();
        s.put("UAV.airspeed", 20.0);
        s.put("Attitude.roll", 33.0);
        Map<String, Double> m = e.evaluateMargins("PositionHold", s).margins();
        assertEquals(0.2, m.get("C1"), TOL, "min(20 - 0, 100 - 20) / 100");
        assertEquals(-0.05, m.get("C8"), TOL, "min(33 + 30, 30 - 33) / 60");
        assertEquals(-28.0 / 60, m.get("C31"), TOL, "oclIsInState is +1000; min(33 - 0, 5 - 33) / 60");
        assertEquals(7.6, m.get("C5"), TOL, "min(max(45, -45), max(7.6, -7.6))");
        assertEquals(7.0, e.evaluateMargins("Armed", s).margins().get("C15"), TOL, "min(+1000, (80 - 10) / 10)");
    }

    @Test
    void shouldGiveABoundItsSignByWhetherTheComparisonIncludesIt() {
        ConstraintEvaluator e = Published.handler().evaluator();
        Map<String, Double> s = Published.nominal();
        s.put("UAV.airspeed", 0.0);
        s.put("UAV.thrust", 1.0);
        Map<String, Double> m = e.evaluateMargins("Armed", s).margins();
        assertEquals(-Margins.ON_BOUND, m.get("C1"), "airspeed > 0 at 0: violated");
        assertEquals(Margins.ON_BOUND, m.get("C3"), "thrust <= 1 at 1: satisfied");
    }

    /** Constraints written for this test on the published model, through the real parser. */
    private static ConstraintEvaluator custom(String... bodies) {
        ModelHandler h = Published.handler();
        List<OclDocument.Invariant> invariants = new ArrayList<>();
        for (int i = 0; i < bodies.length; i++) {
            invariants.add(new OclDocument.Invariant("T" + (i + 1), "ArduCopter", bodies[i], i + 1, 1, "test.ocl"));
        }
        return new ConstraintEvaluator(h.model(), h.flat(), h.instances(), List.of(), invariants);
    }

    @Test
    void shouldComputeEachOperatorsMarginIncludingWhatOclShortCircuits() {
        ConstraintEvaluator e = custom(
                "self.airspeed > 10 and self.groundspeed > 10",
                "self.airspeed > 10 or self.groundspeed > 10",
                "self.airspeed > 10 implies self.groundspeed > 10",
                "not (self.airspeed > 10)",
                "self.airspeed > 10 xor self.groundspeed > 10",
                "self.airspeed = 10",
                "self.airspeed <> 10",
                "if self.airspeed > 10 then self.groundspeed < 10 else self.groundspeed > 20 endif",
                "let v : Real = self.airspeed * 2 in v <= 10",
                "self.airspeed > self.groundspeed",
                "let v : Real = self.airspeed in v > 10 or self.thrust >= 0");
        assertEquals(10.0, e.marginScales().get("UAV.airspeed"));
        Map<String, Double> s = Published.nominal();
        s.put("UAV.airspeed", 5.0);
        s.put("UAV.groundspeed", 0.0);
        Map<String, Double> m = assertAgrees(e, "Armed", s).margins();
        assertEquals(-1.0, m.get("T1"), TOL, "OCL stops at the false lhs; the margin is min(-0.5, -1.0)");
        assertEquals(-0.5, m.get("T2"), TOL);
        assertEquals(0.5, m.get("T3"), TOL, "OCL stops at the false lhs; max(0.5, -1.0)");
        assertEquals(0.5, m.get("T4"), TOL);
        assertEquals(-0.5, m.get("T5"), TOL, "max(min(-0.5, 1.0), min(0.5, -1.0))");
        assertEquals(-0.5, m.get("T6"), TOL);
        assertEquals(0.5, m.get("T7"), TOL);
        assertEquals(-2.0, m.get("T8"), TOL, "else branch: (0 - 20) / 10, groundspeed's bounds 10 and 20 span 10");
        assertEquals(0.0, m.get("T9"), 1e-8, "the let variable 2 * 5 = 10 <= 10, on the bound");
        assertEquals(Margins.ON_BOUND, m.get("T9"));
        assertEquals(0.5, m.get("T10"), TOL, "(5 - 0) / max(scale airspeed, scale groundspeed) = 5 / 10");
        assertEquals(0.5, m.get("T11"), TOL, "max(5 - 10, 0.5 - 0): a let variable is no key (scale 1), thrust's is 1");
        s.put("UAV.airspeed", 15.0);
        m = assertAgrees(e, "Armed", s).margins();
        assertEquals(1.0, m.get("T8"), TOL, "then branch: (10 - 0) / 10");
        s.put("UAV.groundspeed", 12.0);
        m = assertAgrees(e, "Armed", s).margins();
        assertEquals(-0.2, m.get("T8"), TOL, "then branch: 10 - 12");
        assertEquals(0.2, m.get("T1"), TOL);
        assertEquals(0.5, m.get("T2"), TOL, "OCL stops at the true lhs; the margin is max(0.5, 0.2)");
    }

    @Test
    void shouldLeaveUndefinedUndefinedAndTakeTheDecidingOperandWhereOclDefinesTheValue() {
        ConstraintEvaluator e = custom(
                "self.airspeed > 10 and self.groundspeed > 10",
                "self.airspeed > 10 or self.groundspeed > 10",
                "self.oclIsInState(Armed) and self.airspeed > 10");
        Map<String, Double> s = Published.nominal();
        s.put("UAV.airspeed", 5.0);
        s.remove("UAV.groundspeed");
        ConstraintEvaluator.MarginResult r = assertAgrees(e, "Armed", s);
        assertEquals(List.of("T1", "T3"), r.verdicts().failed(), "false and invalid is false");
        assertEquals(-0.5, r.margins().get("T1"), TOL);
        assertEquals(List.of("T2"), r.verdicts().undefined(), "false or invalid is invalid");
        assertNull(r.margins().get("T2"));
        assertEquals(-0.5, r.margins().get("T3"), TOL, "min(+1000, -0.5)");
        s.remove("UAV.airspeed");
        assertNull(assertAgrees(e, "Armed", s).margins().get("T3"));
    }

    @Test
    void gatewayShouldReturnMarginsBesideTheVerdictsNullWhereUndefined() throws IOException {
        Gateway g = new Gateway(Published.handler());
        var results = ModelHandler.JSON.readTree(g.evaluateBatch("TakeOff",
                "[{\"UAV.airspeed\": 0, \"UAV.groundspeed\": 5}, {\"UAV.groundspeed\": 12}]"));
        assertEquals("C1", results.get(0).get("failed").get(0).asText());
        assertEquals(-Margins.ON_BOUND, results.get(0).get("margins").get("C1").asDouble());
        assertEquals(0.05, results.get(0).get("margins").get("C17").asDouble(), TOL);
        assertTrue(results.get(1).get("margins").get("C1").isNull());
        assertEquals(-0.02, results.get(1).get("margins").get("C17").asDouble(), TOL);
        long applicable = Published.handler().evaluator().constraints().stream()
                .filter(c -> c.states().isEmpty() || c.states().contains("TakeOff")).count();
        assertEquals(applicable, results.get(1).get("margins").size(), "one margin per applicable constraint");
    }

    @Test
    void evalLogShouldPrintTheSmallestMarginPerConstraintAndStateWithItsLine() throws IOException {
        Path log = Files.writeString(dir.resolve("flight.csv"), "time,state,UAV.airspeed,Battery.level,UAV.groundspeed\n"
                + "0.0,Armed,0,80,0\n0.5,Armed,0,8,0\n1.0,TakeOff,3.5,79,2\n1.5,TakeOff,,79,12\n");
        String[] args = {"eval-log", "--model", Published.model().toString(), "--constraints",
            Published.constraints().toString(), "--log", log.toString(), "--margins"};
        ByteArrayOutputStream json = new ByteArrayOutputStream();
        String[] jsonArgs = java.util.stream.Stream.concat(java.util.Arrays.stream(args), java.util.stream.Stream.of("--json"))
                .toArray(String[]::new);
        assertEquals(0, Cli.run(jsonArgs, new PrintStream(json, true, StandardCharsets.UTF_8), System.err));
        var rows = ModelHandler.JSON.readTree(json.toString(StandardCharsets.UTF_8));
        var armed = rows.get(0).get("min_margins");
        assertEquals(-0.2, armed.get("C7").get("margin").asDouble(), TOL, "(8 - 10) / 10");
        assertEquals(3, armed.get("C7").get("line").asInt());
        assertEquals(-Margins.ON_BOUND, armed.get("C1").get("margin").asDouble());
        assertEquals(2, armed.get("C1").get("line").asInt(), "the first line that reached it");
        var takeOff = rows.get(1).get("min_margins");
        assertEquals(-0.02, takeOff.get("C17").get("margin").asDouble(), TOL, "min(12 - 0, 10 - 12) / 100");
        assertEquals(5, takeOff.get("C17").get("line").asInt());
        assertEquals(0.035, takeOff.get("C16").get("margin").asDouble(), TOL, "line 5 leaves it undefined");
        assertTrue(takeOff.get("C6").get("margin").isNull(), "no altitude in the log");
        ByteArrayOutputStream text = new ByteArrayOutputStream();
        assertEquals(0, Cli.run(args, new PrintStream(text, true, StandardCharsets.UTF_8), System.err));
        String printed = text.toString(StandardCharsets.UTF_8);
        assertTrue(printed.contains("smallest margin per constraint"), printed);
        String armedLine = printed.lines().filter(l -> l.startsWith("Armed ") && l.contains("=")).findFirst().orElseThrow();
        assertTrue(armedLine.matches("Armed\\s+C7=-0\\.2000\\(3\\) C15=-0\\.2000\\(3\\) C1=-1\\.000e-09\\(2\\) .*C6=undefined.*"), armedLine);
    }
}
