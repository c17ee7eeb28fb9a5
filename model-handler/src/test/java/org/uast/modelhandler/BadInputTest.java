package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;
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

/** Each kind of bad input gives a clear error naming file, line and element; check exits non-zero. */
class BadInputTest {
    @TempDir
    Path dir;

    private static List<String> messages(ModelException e) {
        return e.diagnostics().stream().map(Diagnostic::toString).toList();
    }

    private ModelException loadFails(Path model) {
        return assertThrows(ModelException.class, () -> Loader.load(model));
    }

    private ModelException constraintsFail(String resource) {
        Path model = Published.model();
        return assertThrows(ModelException.class, () -> ModelHandler.open(model, List.of(Published.resource(resource))));
    }

    @Test
    void shouldLoadTheMiniModel() {
        ModelHandler h = ModelHandler.open(MiniModel.write(dir, MiniModel.Breakage.NONE), List.of(write("ok.ocl",
                "context Drone inv: self.oclIsInState(Fast) implies self.airspeed > 10\n")));
        assertEquals(List.of("Idle", "Flying_Slow", "Flying_Fast"), h.flat().states().stream().map(FlatMachine.FlatState::name).toList());
        assertEquals(List.of("C1"), h.evaluator().evaluate("Flying_Fast", Map.of("UAV.airspeed", 3.5)).failed());
        assertEquals(List.of(), h.evaluator().evaluate("Flying_Slow", Map.of("UAV.airspeed", 3.5)).failed());
    }

    @Test
    void shouldReportMalformedXmlWithLineAndColumn() throws IOException {
        Path model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        List<String> lines = Files.readAllLines(model);
        lines.set(3, lines.get(3).replace(">", ""));
        Files.write(model, lines);
        ModelException e = loadFails(model);
        assertEquals(1, e.diagnostics().size());
        Diagnostic d = e.diagnostics().get(0);
        assertEquals(model.toString(), d.file());
        assertEquals(5, d.line());
        assertEquals("malformed XML", d.message().substring(0, 13));
    }

    @Test
    void shouldReportAMissingProfile() throws IOException {
        Path model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        Files.delete(dir.resolve("Mini.profile.uml"));
        ModelException e = loadFails(model);
        assertEquals(3, e.diagnostics().size());
        assertDiagnostic(e.diagnostics().get(0), model, lineOf(model, "<profileApplication", 1), "applied profile not found: " + dir.resolve("Mini.profile.uml"),
                "profileApplication ");
        assertEquals(Diagnostic.Severity.WARNING, e.diagnostics().get(0).severity());
        assertDiagnostic(e.diagnostics().get(1), model, lineOf(model, "<MiniProfile:UAV", 1), "stereotype application MiniProfile:UAV cannot be read: no loaded "
                + "profile has namespace http://uast.org/test/MiniProfile (is the profile file missing, or was the model saved against another version of it?)", "MiniProfile:UAV ");
        assertDiagnostic(e.diagnostics().get(2), model, lineOf(model, "<MiniProfile:Flying", 1), "stereotype application MiniProfile:Flying cannot be read: no loaded "
                + "profile has namespace http://uast.org/test/MiniProfile (is the profile file missing, or was the model saved against another version of it?)", "MiniProfile:Flying ");
    }

    @Test
    void shouldReportAnUndefinedProfile() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.UNDEFINED_PROFILE);
        ModelException e = loadFails(model);
        assertEquals(1, e.diagnostics().size());
        assertDiagnostic(e.diagnostics().get(0), model, lineOf(model, "<profileApplication", 1),
                "profile MiniProfile is not defined (no Ecore definition; define it in Papyrus)", "MiniProfile");
    }

    @Test
    void shouldReportAnUnknownStereotype() throws IOException {
        Path model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        Files.writeString(model, Files.readString(model).replace("MiniProfile:UAV ", "MiniProfile:Glider "));
        ModelException e = loadFails(model);
        assertEquals(1, e.diagnostics().size());
        assertDiagnostic(e.diagnostics().get(0), model, lineOf(model, "<MiniProfile:Glider", 1), "unknown stereotype Glider: profile MiniProfile defines no such stereotype",
                "MiniProfile:Glider ");
    }

    @Test
    void shouldReportAnEmptyStateMachine() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.EMPTY_MACHINE);
        ModelException e = assertThrows(ModelException.class, () -> Flattener.flatten(Loader.load(model)));
        assertEquals(List.of("<" + model + ":5:99>: the state machine has no states [DroneFSM]"), messages(e));
    }

    @Test
    void shouldReportAStateMachineWithNoWayIn() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.NO_INITIAL_TRANSITION);
        ModelException e = assertThrows(ModelException.class, () -> Flattener.flatten(Loader.load(model)));
        assertEquals(List.of("<" + model + ":5:99>: no state is reachable: the initial pseudostate of the top region leads "
                + "nowhere [DroneFSM]"), messages(e));
    }

    @Test
    void shouldReportDuplicateClassNames() {
        Path model = MiniModel.write(dir, MiniModel.Breakage.DUPLICATE_CLASS);
        ModelException e = loadFails(model);
        assertEquals(List.of("<" + model + ":" + lineOf(model, "name=\"Drone\"", 2) + ":90>: duplicate class name Drone [Drone]"),
                messages(e));
    }

    @Test
    void shouldReportAnOclSyntaxErrorAtItsLineAndColumn() {
        assertEquals(List.of("<" + Published.resource("ocl/syntax-error.ocl") + ":3:48>: OCL: \">\" unexpected token(s) [broken]"),
                messages(constraintsFail("ocl/syntax-error.ocl")));
    }

    @Test
    void shouldReportAnUnknownProperty() {
        assertEquals(List.of("<" + Published.resource("ocl/unknown-property.ocl") + ":2:15>: OCL: Unrecognized variable: (airsped) [misspelt]"),
                messages(constraintsFail("ocl/unknown-property.ocl")));
    }

    @Test
    void shouldReportAnUnknownStateInOclIsInState() {
        assertEquals(List.of("<" + Published.resource("ocl/unknown-state.ocl") + ":1:31>: OCL: No such state ([Hovering]) in type "
                + "(ArduCopter) [hover]"), messages(constraintsFail("ocl/unknown-state.ocl")));
    }

    @Test
    void shouldReportATypeError() {
        assertEquals(List.of("<" + Published.resource("ocl/type-error.ocl") + ":1:31>: OCL: Cannot find operation (and(Boolean)) for "
                + "the type (Integer) [typed]"), messages(constraintsFail("ocl/type-error.ocl")));
    }

    @Test
    void shouldReportAnUnknownContext() {
        assertEquals(List.of("<" + Published.resource("ocl/unknown-context.ocl") + ":1:21>: unknown context Glider: no class or "
                + "stereotype of that name in ArduCopter [C1]"), messages(constraintsFail("ocl/unknown-context.ocl")));
    }

    @Test
    void shouldRefuseNonFiniteAndOversizedSamplesAndStayUsable() {
        ModelHandler h = Published.handler();
        ModelException nan = assertThrows(ModelException.class, () -> h.evaluate("TakeOff", "{\"UAV.airspeed\": NaN}"));
        assertEquals(List.of("<sample>: sample value is not a finite number: NaN [UAV.airspeed]"), messages(nan));
        ModelException inf = assertThrows(ModelException.class,
                () -> h.evaluateBatch("TakeOff", "[{\"UAV.thrust\": 0.5}, {\"UAV.heading\": -Infinity}]"));
        assertEquals(List.of("<samples[1]>: sample value is not a finite number: -Infinity [UAV.heading]"), messages(inf));
        StringBuilder big = new StringBuilder("{");
        for (int i = 0; i <= InstanceModel.MAX_SAMPLE_KEYS; i++) {
            big.append(i == 0 ? "" : ",").append("\"K.k").append(i).append("\": 1");
        }
        ModelException oversized = assertThrows(ModelException.class, () -> h.evaluate("TakeOff", big.append("}").toString()));
        assertEquals(List.of("<sample>: oversized sample: 4097 keys, at most 4096 [sample]"), messages(oversized));
        ModelException text = assertThrows(ModelException.class, () -> h.evaluate("TakeOff", "{\"UAV.thrust\": \"high\"}"));
        assertEquals(List.of("<sample>: sample value is not a number: \"high\" [UAV.thrust]"), messages(text));
        ModelException json = assertThrows(ModelException.class, () -> h.evaluate("TakeOff", "{\"UAV.thrust\": 0.5"));
        assertEquals("<sample:1:19>: malformed JSON", messages(json).get(0).substring(0, 29));
        ModelException state = assertThrows(ModelException.class, () -> h.evaluate("Hovering", "{}"));
        assertEquals(List.of("<request>: unknown state Hovering [Hovering]"), messages(state));
        // The handler answers the next good call.
        assertEquals("{\"failed\":[],\"undefined\":[]", h.evaluate("TakeOff", "{\"UAV.airspeed\": 5, \"UAV.groundspeed\": 5, "
                + "\"UAV.thrust\": 0.5, \"UAV.heading\": 50, \"Location.latitude\": 45, \"Location.longitude\": 7, "
                + "\"LocationGlobalRelative.altitude_AGL\": 20, \"Battery.level\": 80, \"Attitude.roll\": 1, \"Attitude.pitch\": 1, "
                + "\"Attitude.yaw\": 1, \"Attitude.roll_speed\": 1, \"Attitude.pitch_speed\": 1, \"Attitude.yaw_speed\": 1, "
                + "\"Attitude.yaw_rate\": 1}").replaceAll(",\"micros\":.*", ""));
    }

    @Test
    void checkShouldExitNonZeroOnBadInput() throws IOException {
        ByteArrayOutputStream out = new ByteArrayOutputStream();
        int code = Cli.run(new String[] {"check", "--model", Published.model().toString(), "--constraints",
                Published.resource("ocl/unknown-property.ocl").toString()}, new PrintStream(out, true, StandardCharsets.UTF_8),
                System.err);
        assertEquals(1, code);
        String text = out.toString(StandardCharsets.UTF_8);
        assertEquals("findings: 1 errors, 0 warnings", text.lines().filter(l -> l.startsWith("findings")).findFirst().orElseThrow());
    }

    private static void assertDiagnostic(Diagnostic d, Path file, int line, String message, String elementPrefix) {
        assertEquals(file.toString(), d.file());
        assertEquals(line, d.line(), d::toString);
        assertEquals(message, d.message());
        assertTrue(d.element().startsWith(elementPrefix), d::toString);
    }

    /** The 1-based line of the n-th line of {@code file} containing {@code needle}. */
    private static int lineOf(Path file, String needle, int n) {
        try {
            List<String> lines = Files.readAllLines(file);
            for (int i = 0, seen = 0; i < lines.size(); i++) {
                if (lines.get(i).contains(needle) && ++seen == n) {
                    return i + 1;
                }
            }
        } catch (IOException e) {
            throw new java.io.UncheckedIOException(e);
        }
        throw new AssertionError(needle + " not in " + file);
    }

    private Path write(String name, String text) {
        try {
            return Files.writeString(dir.resolve(name), text);
        } catch (IOException e) {
            throw new java.io.UncheckedIOException(e);
        }
    }
}
