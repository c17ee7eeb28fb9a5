package org.uast.modelhandler;

import static org.junit.jupiter.api.Assertions.assertEquals;

import java.io.ByteArrayOutputStream;
import java.io.IOException;
import java.io.PrintStream;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.List;

import org.junit.jupiter.api.BeforeEach;
import org.junit.jupiter.api.Test;
import org.junit.jupiter.api.io.TempDir;

/** eval-log's CSV input (RFC 4180, strict numbers, named problems) and its per-sample output, on the mini model. */
class EvalLogTest {
    @TempDir
    Path dir;
    private Path model;
    private Path constraints;

    /** What a run printed and returned. */
    private record Run(int code, String out, String err) {
    }

    @BeforeEach
    void writeModel() throws IOException {
        model = MiniModel.write(dir, MiniModel.Breakage.NONE);
        constraints = Files.writeString(dir.resolve("mini.ocl"), "context Drone\n"
                + "inv fast: self.oclIsInState(Fast) implies self.airspeed > 10\n"
                + "inv bounded: self.airspeed < 100\n");
    }

    private Run evalLog(Path log, String... extra) {
        ByteArrayOutputStream out = new ByteArrayOutputStream();
        ByteArrayOutputStream err = new ByteArrayOutputStream();
        List<String> args = new ArrayList<>(List.of("eval-log", "--model", model.toString(), "--constraints",
                constraints.toString(), "--log", log.toString()));
        args.addAll(List.of(extra));
        int code = Cli.run(args.toArray(String[]::new), new PrintStream(out, true, StandardCharsets.UTF_8),
                new PrintStream(err, true, StandardCharsets.UTF_8));
        return new Run(code, out.toString(StandardCharsets.UTF_8), err.toString(StandardCharsets.UTF_8));
    }

    private Path csv(String name, String text) throws IOException {
        return Files.writeString(dir.resolve(name), text);
    }

    @Test
    void shouldReadRfc4180WithAByteOrderMarkAndWriteEachSamplesVerdicts() throws IOException {
        Path log = csv("flight.csv", "\uFEFFtime,\"state\",UAV.airspeed\r\n0.5,\"Flying_Fast\",\"12.5\"\r\n1,Flying_Fast,3\r\n"
                + "1.5,Idle,\r\n");
        Path perSample = dir.resolve("verdicts.csv");
        Run run = evalLog(log, "--per-sample", perSample.toString());
        assertEquals(new Run(0, String.format("%-30s %8s  %s%n", "state", "samples", "violated constraints (samples) / undefined")
                + String.format("%-30s %8d  %s%n", "Flying_Fast", 2, "fast(1)")
                + String.format("%-30s %8d  %s%n", "Idle", 1, "- / undefined bounded(1)"), ""), run);
        List<String[]> rows = Files.readString(perSample).lines().map(l -> l.split(",", -1)).toList();
        assertEquals("line,time,state,fast,bounded|2,0.5,Flying_Fast,ok,ok|3,1.0,Flying_Fast,failed,ok|"
                + "4,1.5,Idle,n/a,undefined", String.join("|", rows.stream().map(r -> String.join(",", List.of(r).subList(0, 5))).toList()));
        // Margins: airspeed's bounds 10 and 100 span 90; empty where n/a or undefined.
        assertEquals(List.of("fast.margin", "bounded.margin"), List.of(rows.get(0)).subList(5, 7));
        assertEquals(2.5 / 90, Double.parseDouble(rows.get(1)[5]), 1e-12);
        assertEquals(87.5 / 90, Double.parseDouble(rows.get(1)[6]), 1e-12);
        assertEquals(-7.0 / 90, Double.parseDouble(rows.get(2)[5]), 1e-12);
        assertEquals(List.of("", ""), List.of(rows.get(3)).subList(5, 7));
    }

    @Test
    void shouldWritePerSampleVerdictsAsJson() throws IOException {
        Path log = csv("flight.csv", "state,UAV.airspeed\nFlying_Fast,3\n");
        Path perSample = dir.resolve("verdicts.json");
        assertEquals(0, evalLog(log, "--per-sample", perSample.toString()).code());
        var written = ModelHandler.JSON.readTree(Files.readString(perSample));
        var margins = ((com.fasterxml.jackson.databind.node.ObjectNode) written.get(0)).remove("margins");
        assertEquals("[{\"line\":2,\"time\":null,\"state\":\"Flying_Fast\",\"verdicts\":{\"fast\":\"failed\",\"bounded\":\"ok\"}}]",
                written.toString());
        assertEquals(-7.0 / 90, margins.get("fast").asDouble(), 1e-12, "(3 - 10) / 90");
        assertEquals(97.0 / 90, margins.get("bounded").asDouble(), 1e-12);
    }

    @Test
    void shouldRefuseNumbersJavaWouldTakeButAreNotDecimal() throws IOException {
        for (String cell : List.of("30d", "0x1p3", "NaN", "Infinity", "1,5")) {
            Path log = csv("bad.csv", "state,UAV.airspeed\nIdle,\"" + cell + "\"\n");
            assertEquals(new Run(1, "", "<" + log + ":2:6>: not a number: " + cell + " (want a decimal number such as -12.5"
                    + " or 1e-3) [UAV.airspeed]\n"), evalLog(log));
        }
    }

    @Test
    void shouldRefuseADuplicateColumn() throws IOException {
        Path log = csv("dup.csv", "state,UAV.airspeed,UAV.airspeed\nIdle,1,2\n");
        assertEquals(new Run(1, "", "<" + log + ":1:20>: duplicate column UAV.airspeed (first at column 7) [UAV.airspeed]\n"),
                evalLog(log));
    }

    @Test
    void shouldWarnOfAColumnThatMapsToNoKeyAndOfAConstraintUndefinedOnEverySample() throws IOException {
        Path log = csv("typo.csv", "state,UAV.airsped\nIdle,5\nFlying_Slow,6\n");
        Run run = evalLog(log);
        assertEquals(0, run.code());
        assertEquals("warning <" + log + ":1:7>: column UAV.airsped maps to no flight-data key of the model: its values are"
                + " ignored [UAV.airsped]\nwarning <" + log + ">: constraint bounded is undefined on every sample where it"
                + " applies (2): a key it needs is missing from the log, or it is undefined for every value [bounded]\n", run.err());
    }

    @Test
    void shouldSayAHeaderOnlyFileHasNoSamples() throws IOException {
        Path log = csv("empty.csv", "time,state,UAV.airspeed\n");
        assertEquals(new Run(1, "", "<" + log + ":1:1>: no samples: the CSV has a header and no rows [" + log + "]\n"), evalLog(log));
    }

    @Test
    void shouldNameTheFileOfEveryInputError() throws IOException {
        Path directory = Files.createDirectory(dir.resolve("logs"));
        assertEquals(new Run(1, "", "<" + directory + ">: cannot read the log: it is a directory [" + directory + "]\n"),
                evalLog(directory));
        Path missing = dir.resolve("missing.csv");
        assertEquals(new Run(1, "", "<" + missing + ">: cannot read the log: no such file [" + missing + "]\n"), evalLog(missing));
        Path binary = Files.write(dir.resolve("flight.bin"), new byte[] {(byte) 0xA3, (byte) 0x95, (byte) 0x80, 0x00, 0x59});
        assertEquals(new Run(1, "", "<" + binary + ":1:1>: not UTF-8 text (a binary file? a .tlog or .bin log is converted to"
                + " this CSV by aitester eval-log) [" + binary + "]\n"), evalLog(binary));
        Path unknownState = csv("state.csv", "UAV.airspeed,state\n1,Hovering\n");
        assertEquals(new Run(1, "", "<" + unknownState + ":2:3>: unknown state Hovering [Hovering]\n"), evalLog(unknownState));
    }
}
