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

import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;

/** The command line (picocli): usage on --help, usage errors, and messages in words, never exception class names. */
class CliTest {
    @TempDir
    Path dir;

    private record Run(int code, String out, String err) {
    }

    private static Run cli(String... args) {
        ByteArrayOutputStream out = new ByteArrayOutputStream();
        ByteArrayOutputStream err = new ByteArrayOutputStream();
        int code = Cli.run(args, new PrintStream(out, true, StandardCharsets.UTF_8), new PrintStream(err, true, StandardCharsets.UTF_8));
        return new Run(code, out.toString(StandardCharsets.UTF_8), err.toString(StandardCharsets.UTF_8));
    }

    @Test
    void helpShouldPrintTheUsageOfTheJarAndOfEachCommand() {
        Run help = cli("--help");
        assertEquals(0, help.code());
        assertEquals("Usage: model-handler.jar [-hV] [COMMAND]", help.out().lines().findFirst().orElseThrow());
        assertEquals(List.of("  check     Print the model's counts, its flattened machine and every finding;",
                "  eval-log  Evaluate a CSV of samples (a state column, flight-data key columns,",
                "  serve     Serve the model over py4j on 127.0.0.1 (a free port; the token is",
                "  bench     Evaluation throughput inside the JVM (for bench/ocl_eval.py).",
                "  help      Display help information about the specified command."),
                help.out().lines().filter(l -> l.matches("  [a-z-]+ .*")).toList());
        for (String command : List.of("check", "eval-log", "serve", "bench")) {
            Run usage = cli(command, "--help");
            assertEquals(0, usage.code());
            assertTrue(usage.out().startsWith("Usage: model-handler.jar " + command + " "), usage.out());
            assertTrue(usage.out().contains("--constraints=C.ocl") && usage.out().contains("--map=KEY=Class.attribute"), usage.out());
        }
        assertTrue(cli("help", "eval-log").out().contains("--per-sample=FILE"));
    }

    @Test
    void aBadCommandLineShouldPrintTheErrorAndTheUsage() {
        Run unknown = cli("frobnicate");
        assertEquals(2, unknown.code());
        assertEquals("Unmatched argument at index 0: 'frobnicate'", unknown.err().lines().findFirst().orElseThrow());
        Run missing = cli("check", "--model", "M.uml");
        assertEquals(2, missing.code());
        assertEquals("Missing required option: '--constraints=C.ocl'", missing.err().lines().findFirst().orElseThrow());
        Run none = cli();
        assertEquals(2, none.code());
        assertEquals("a command is required: check, eval-log, serve or bench", none.err().lines().findFirst().orElseThrow());
    }

    @Test
    void aMissingModelShouldBeNamedWithoutAPosition() {
        Path model = dir.resolve("absent.uml");
        Run run = cli("check", "--model", model.toString(), "--constraints", "c.ocl");
        assertEquals(new Run(1, "findings: 1 errors, 0 warnings\nerror   <" + model + ">: file not found [" + model + "]\n", ""), run);
        Run json = cli("check", "--model", model.toString(), "--constraints", "c.ocl", "--json");
        assertEquals(1, json.code());
        assertEquals("{\"severity\":\"error\",\"file\":\"" + model + "\",\"line\":null,\"column\":null,\"message\":\"file not found\","
                + "\"element\":\"" + model + "\",\"text\":\"<" + model + ">: file not found [" + model + "]\"}",
                readJson(json.out()).get("findings").get(0).toString());
    }

    private static com.fasterxml.jackson.databind.JsonNode readJson(String text) {
        try {
            return ModelHandler.JSON.readTree(text);
        } catch (IOException e) {
            throw new java.io.UncheckedIOException(e);
        }
    }

    @Test
    void gatewayRequestsShouldBeAnsweredInWords() throws IOException {
        Gateway g = new Gateway(ModelHandler.open(MiniModel.write(dir, MiniModel.Breakage.NONE),
                List.of(Files.writeString(dir.resolve("c.ocl"), "context Drone inv: self.airspeed < 100\n"))));
        assertEquals("<request>: no state given (null) [state]",
                assertThrows(ModelException.class, () -> g.evaluate(null, "{}")).getMessage());
        assertEquals("<request>: no event given (null) [event]",
                assertThrows(ModelException.class, () -> g.resolve("Idle", null, "{}")).getMessage());
        assertEquals("<" + dir + ">: cannot save the instance model: it is a directory [saveInstanceModel]",
                assertThrows(ModelException.class, () -> g.saveInstanceModel(dir.toString())).getMessage());
        // The documented request-size limit (docs/INTERFACES.md): refused before parsing, the gateway stays up.
        String oversized = "[" + " ".repeat(ModelHandler.MAX_REQUEST_CHARS - 1) + "]";
        assertEquals("<samples>: oversized request: 8388609 characters, at most 8388608 [samples]",
                assertThrows(ModelException.class, () -> g.evaluateBatch("Idle", oversized)).getMessage());
        assertEquals("[]", g.evaluateBatch("Idle", "[" + " ".repeat(ModelHandler.MAX_REQUEST_CHARS - 2) + "]"));
    }
}
