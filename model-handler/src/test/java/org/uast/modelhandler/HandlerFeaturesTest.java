package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;
import static org.junit.jupiter.api.Assertions.assertNull;
import static org.junit.jupiter.api.Assertions.assertThrows;
import static org.junit.jupiter.api.Assertions.assertTrue;

import java.io.ByteArrayOutputStream;
import java.io.IOException;
import java.io.PrintStream;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.List;
import java.util.Map;

import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;

/** Constraint formats, guards, the instance model on disk, the CLI and the gateway object. */
class HandlerFeaturesTest {
    @TempDir
    Path dir;

    @Test
    void shouldAcceptPaperAndCompleteOclFormatsWithContextByStereotype() {
        ModelHandler h = ModelHandler.open(Published.model(), List.of(Published.resource("ocl/mixed-formats.ocl")));
        List<ConstraintEvaluator.Compiled> cs = h.evaluator().constraints();
        assertEquals(List.of("C1", "climbing_airspeed", "C3", "C4"), cs.stream().map(ConstraintEvaluator.Compiled::id).toList());
        assertEquals(List.of("ArduCopter", "ArduCopter", "ArduCopter", "CopterLocation"),
                cs.stream().map(ConstraintEvaluator.Compiled::context).toList());
        assertEquals(7, cs.get(1).line());
        Map<String, Double> s = Published.nominal();
        s.put("UAV.airspeed", 25.0);
        s.put("Battery.level", 10.25);
        s.put("LocationGlobalRelative.altitude_AGL", -0.5);
        assertEquals(List.of("climbing_airspeed", "C3", "C4"), h.evaluator().evaluate("Climb_TurningRight", s).failed());
        assertEquals(List.of("C3", "C4"), h.evaluator().evaluate("TakeOff", s).failed());
    }

    @Test
    void shouldResolveAChoiceByItsGuardOnTheSample() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.GUARDED_CHOICE);
        ModelHandler h = ModelHandler.open(model, List.of(write("c.ocl", "context Drone inv: self.airspeed >= 0\n")));
        List<FlatMachine.FlatTransition> go = h.flat().outgoing("Idle", "go");
        assertEquals(List.of("Flying_Slow", "Idle"), go.stream().map(FlatMachine.FlatTransition::target).toList());
        assertEquals("self.airspeed > 10", go.get(0).guard());
        assertEquals("Flying_Slow", h.resolve("Idle", "go", "{\"UAV.airspeed\": 12.5}"));
        assertEquals("Idle", h.resolve("Idle", "go", "{\"UAV.airspeed\": 3}"));
        ModelException e = assertThrows(ModelException.class, () -> h.resolve("Idle", "faster", "{}"));
        assertEquals("<request>: no transition on faster from Idle [faster]", e.getMessage());
    }

    @Test
    void shouldFlattenOrthogonalRegionsIntoTheirProduct() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.ORTHOGONAL);
        ModelHandler h = ModelHandler.open(model, List.of(write("o.ocl",
                "context Drone inv lit_is_slow: self.oclIsInState(Lit) implies self.airspeed < 5\n")));
        FlatMachine f = h.flat();
        assertEquals(List.of("Idle", "Flying_Slow_Dark", "Flying_Fast_Dark", "Flying_Slow_Lit", "Flying_Fast_Lit"),
                f.states().stream().map(FlatMachine.FlatState::name).toList());
        assertEquals("Flying_Fast_Lit", f.outgoing("Flying_Slow_Lit", "faster").get(0).target());
        assertEquals("Flying_Fast_Lit", f.outgoing("Flying_Fast_Dark", "lightOn").get(0).target());
        assertEquals("Idle", f.outgoing("Flying_Fast_Lit", "land").get(0).target());
        assertEquals(java.util.Set.of("Flying_Slow_Lit", "Flying_Fast_Lit"), h.evaluator().constraints().get(0).states());
        assertEquals(List.of("lit_is_slow"), h.evaluator().evaluate("Flying_Fast_Lit", Map.of("UAV.airspeed", 7.5)).failed());
        assertEquals(List.of(), h.evaluator().evaluate("Flying_Fast_Dark", Map.of("UAV.airspeed", 7.5)).failed());
    }

    @Test
    void shouldTakeTheElseBranchWhenTheGuardIsUndefined() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.GUARDED_CHOICE);
        ModelHandler h = ModelHandler.open(model, List.of(write("c.ocl", "context Drone inv: self.airspeed >= 0\n")));
        assertEquals("Idle", h.resolve("Idle", "go", "{}"));
    }

    @Test
    void shouldReturnNullWhenNoGuardHolds() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.GUARDED_CHOICE_WITHOUT_ELSE);
        ModelHandler h = ModelHandler.open(model, List.of(write("c.ocl", "context Drone inv: self.airspeed >= 0\n")));
        assertNull(h.resolve("Idle", "go", "{}"));
        assertEquals("Idle", h.resolve("Idle", "go", "{\"UAV.airspeed\": 10}"));
    }

    @Test
    void shouldSaveTheInstanceModelWithItsSlotValues() throws IOException {
        ModelHandler h = Published.handler();
        Map<String, Double> s = Published.nominal();
        s.put("UAV.thrust", 0.625);
        s.put("Battery.level", 77.0);
        h.evaluator().evaluate("TakeOff", s);
        Path out = dir.resolve("instances.uml");
        h.saveInstanceModel(out.toString());
        String xml = Files.readString(out);
        assertTrue(xml.contains("uml:InstanceSpecification"), xml);
        assertTrue(xml.contains("value=\"0.625\""), xml);
        assertTrue(xml.contains("xmi:type=\"uml:LiteralInteger\"") && xml.contains("value=\"77\""), xml);
        assertEquals(6 + 5, xml.split("<packagedElement xmi:type=\"uml:InstanceSpecification\"", -1).length - 1);
    }

    @Test
    void evalLogShouldPrintViolationsPerState() throws IOException {
        Path log = write("flight.csv", "time,state,UAV.airspeed,Battery.level,UAV.groundspeed\n"
                + "0.0,Armed,0,80,0\n0.5,Armed,0,8,0\n1.0,TakeOff,3.5,79,2\n1.5,TakeOff,,79,12\n");
        ByteArrayOutputStream out = new ByteArrayOutputStream();
        int code = Cli.run(new String[] {"eval-log", "--model", Published.model().toString(), "--constraints",
                Published.constraints().toString(), "--log", log.toString(), "--json"},
                new PrintStream(out, true, StandardCharsets.UTF_8), System.err);
        assertEquals(0, code);
        var rows = ModelHandler.JSON.readTree(out.toString(StandardCharsets.UTF_8));
        assertEquals(2, rows.size());
        assertEquals("Armed", rows.get(0).get("state").asText());
        assertEquals(2, rows.get(0).get("samples").asInt());
        assertEquals(2, rows.get(0).get("failed").get("C1").asInt());
        assertEquals(1, rows.get(0).get("failed").get("C15").asInt());
        assertEquals(1, rows.get(1).get("failed").get("C17").asInt());
        assertEquals(1, rows.get(1).get("undefined").get("C16").asInt());
    }

    @Test
    void evalLogShouldNameTheBadCell() throws IOException {
        Path log = write("bad.csv", "state,UAV.airspeed\nArmed,fast\n");
        ByteArrayOutputStream err = new ByteArrayOutputStream();
        int code = Cli.run(new String[] {"eval-log", "--model", Published.model().toString(), "--constraints",
                Published.constraints().toString(), "--log", log.toString()}, System.out,
                new PrintStream(err, true, StandardCharsets.UTF_8));
        assertEquals(1, code);
        assertEquals("<" + log + ":2:7>: not a number: fast (want a decimal number such as -12.5 or 1e-3) [UAV.airspeed]", err.toString(StandardCharsets.UTF_8).strip());
    }

    @Test
    void gatewayShouldAnswerTheNextGoodCallAfterABadOne() throws IOException {
        Gateway g = new Gateway(Published.handler());
        ModelException e = assertThrows(ModelException.class, () -> g.evaluate("TakeOff", "[1, 2]"));
        assertEquals("<sample:1:1>: expected a JSON object of flight-data keys to numbers [sample]", e.getMessage());
        var result = ModelHandler.JSON.readTree(g.evaluate("TakeOff", "{\"UAV.airspeed\": 0}"));
        assertEquals("C1", result.get("failed").get(0).asText());
        var described = ModelHandler.JSON.readTree(g.describe());
        assertEquals(17, described.get("states").size());
        assertEquals("Climb_TurningLeft", described.get("states").get(9).get("name").asText());
        assertEquals(48, described.get("constraints").size());
        assertTrue(ModelHandler.JSON.readTree(g.check()).get("errors").asInt() >= 2);
    }

    private Path write(String name, String text) {
        try {
            return Files.writeString(dir.resolve(name), text);
        } catch (IOException e) {
            throw new java.io.UncheckedIOException(e);
        }
    }
}
