package org.uast.modelhandler;

import java.io.IOException;
import java.io.PrintStream;
import java.io.UncheckedIOException;
import java.io.Writer;
import java.nio.ByteBuffer;
import java.nio.CharBuffer;
import java.nio.charset.CharsetDecoder;
import java.nio.charset.CoderResult;
import java.nio.charset.CodingErrorAction;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;
import java.util.Set;
import java.util.TreeMap;
import java.util.function.Consumer;
import java.util.regex.Pattern;

import com.fasterxml.jackson.databind.node.ArrayNode;
import com.fasterxml.jackson.databind.node.ObjectNode;
import org.apache.commons.csv.CSVFormat;
import org.apache.commons.csv.CSVParser;
import org.apache.commons.csv.CSVPrinter;
import org.apache.commons.csv.CSVRecord;
import org.jspecify.annotations.Nullable;

/**
 * {@code eval-log}: the offline oracle. Reads a CSV of samples (RFC 4180 through Apache Commons CSV, UTF-8, an
 * optional byte-order mark; a {@code state} column, flight-data key columns, an optional {@code time} column; an
 * empty cell is a missing key) and prints, per state, the samples seen and how often each constraint failed or was
 * undefined; {@code --per-sample FILE} also writes each sample's verdict and margin on each constraint, and
 * {@code --margins} prints each constraint's smallest margin per state ({@link MarginSummary}).
 */
final class EvalLog {
    static final String STATE = "state";
    static final String TIME = "time";
    /** A decimal number: no {@code 30d}, hex floats, {@code NaN} or {@code Infinity}, which Java's parser takes. */
    private static final Pattern NUMBER = Pattern.compile("[+-]?(\\d+(\\.\\d*)?|\\.\\d+)([eE][+-]?\\d+)?");

    /** A verdict of one constraint on one sample. */
    enum Verdict {
        OK("ok"), FAILED("failed"), UNDEFINED("undefined"), NOT_APPLICABLE("n/a");

        final String text;

        Verdict(String text) {
            this.text = text;
        }
    }

    /** One evaluated sample: where it was read, its time cell as written, its state, its verdicts and margins. */
    private record Row(int line, @Nullable Double time, String state, Map<String, Verdict> verdicts,
            Map<String, @Nullable Double> margins) {
    }

    private EvalLog() {
    }

    static int run(ModelHandler handler, Path log, boolean json, @Nullable Path perSample, boolean margins,
            PrintStream out, Consumer<Diagnostic> warn) {
        String file = log.toString();
        String text = readUtf8(log);
        List<String> ids = handler.evaluator().constraints().stream().map(ConstraintEvaluator.Compiled::id).toList();
        List<Row> rows = new ArrayList<>();
        String[] header = null;
        try (CSVParser parser = CSVParser.parse(text, CSVFormat.RFC4180.builder().setIgnoreEmptyLines(true).get())) {
            int stateCol = -1;
            int timeCol = -1;
            for (CSVRecord record : parser) {
                int[] where = position(text, (int) record.getCharacterPosition(), record.size());
                if (header == null) {
                    header = header(record, where, file, handler, warn);
                    stateCol = List.of(header).indexOf(STATE);
                    timeCol = List.of(header).indexOf(TIME);
                    continue;
                }
                rows.add(row(handler, record, where, header, stateCol, timeCol, file, ids));
            }
        } catch (IOException | UncheckedIOException | IllegalStateException e) {
            // Commons CSV reports a broken quoted field as "(line N) ..." with the line where it gave up.
            throw new ModelException(Diagnostic.error(file, 0, 0, "malformed CSV: " + e.getMessage(), file));
        }
        if (header == null) {
            throw new ModelException(Diagnostic.error(file, 0, 0, "empty CSV: expected a header with a state column", file));
        }
        if (rows.isEmpty()) {
            throw new ModelException(Diagnostic.error(file, 1, 1, "no samples: the CSV has a header and no rows", file));
        }
        undefinedEverywhere(rows, ids, file, warn);
        if (perSample != null) {
            writePerSample(perSample, rows, ids);
        }
        MarginSummary least = null;
        if (margins) {
            least = new MarginSummary();
            for (Row r : rows) {
                least.add(r.state(), r.line(), r.margins());
            }
        }
        printPerState(rows, json, least, out);
        return 0;
    }

    /** The file as UTF-8 text without its byte-order mark; anything else is refused naming the file. */
    private static String readUtf8(Path log) {
        String file = log.toString();
        byte[] bytes;
        try {
            bytes = Files.readAllBytes(log);
        } catch (IOException e) {
            throw new ModelException(Diagnostic.error(file, 0, 0, "cannot read the log: " + KeyMapping.ioReason(log, e), file));
        }
        CharsetDecoder decoder = StandardCharsets.UTF_8.newDecoder().onMalformedInput(CodingErrorAction.REPORT)
                .onUnmappableCharacter(CodingErrorAction.REPORT);
        ByteBuffer in = ByteBuffer.wrap(bytes);
        CharBuffer chars = CharBuffer.allocate(bytes.length);
        CoderResult result = decoder.decode(in, chars, true);
        int nul = indexOfNul(bytes);
        if (result.isError() || nul >= 0) {
            // A text CSV holds no NUL byte; a binary log almost always does, or is not UTF-8.
            int at = result.isError() ? in.position() : nul;
            int line = 1;
            int lineStart = 0;
            for (int i = 0; i < at; i++) {
                if (bytes[i] == '\n') {
                    line++;
                    lineStart = i + 1;
                }
            }
            throw new ModelException(Diagnostic.error(file, line, at - lineStart + 1, "not UTF-8 text (a binary file? a .tlog or"
                    + " .bin log is converted to this CSV by aitester eval-log)", file));
        }
        chars.flip();
        String text = chars.toString();
        return text.startsWith("\uFEFF") ? text.substring(1) : text;
    }

    private static int indexOfNul(byte[] bytes) {
        for (int i = 0; i < bytes.length; i++) {
            if (bytes[i] == 0) {
                return i;
            }
        }
        return -1;
    }

    /**
     * Line and the column of each field of the record that starts at {@code offset}: positions for messages, from
     * the text itself (quoted fields may hold commas and line breaks).
     */
    private static int[] position(String text, int offset, int fields) {
        int line = 1;
        int lineStart = 0;
        for (int i = 0; i < offset; i++) {
            if (text.charAt(i) == '\n') {
                line++;
                lineStart = i + 1;
            }
        }
        int[] out = new int[fields + 1];
        out[0] = line;
        int field = 1;
        out[field] = offset - lineStart + 1;
        boolean quoted = false;
        for (int i = offset; i < text.length() && field < fields; i++) {
            char c = text.charAt(i);
            if (c == '"') {
                quoted = !quoted;
            } else if (c == '\n' && quoted) {
                lineStart = i + 1;
            } else if (c == ',' && !quoted) {
                out[++field] = i + 1 - lineStart + 1;
            } else if ((c == '\n' || c == '\r') && !quoted) {
                break;
            }
        }
        return out;
    }

    private static String[] header(CSVRecord record, int[] where, String file, ModelHandler handler, Consumer<Diagnostic> warn) {
        String[] header = new String[record.size()];
        Map<String, Integer> seen = new HashMap<>();
        List<Diagnostic> problems = new ArrayList<>();
        Set<String> keys = handler.instances().keys();
        for (int i = 0; i < header.length; i++) {
            header[i] = record.get(i).strip();
            int column = where[i + 1];
            Integer first = seen.putIfAbsent(header[i], column);
            if (header[i].isEmpty()) {
                problems.add(Diagnostic.error(file, where[0], column, "empty column name (column " + (i + 1) + ")", "header"));
            } else if (first != null) {
                problems.add(Diagnostic.error(file, where[0], column, "duplicate column " + header[i] + " (first at column "
                        + first + ")", header[i]));
            } else if (!header[i].equals(STATE) && !header[i].equals(TIME) && !keys.contains(header[i])) {
                warn.accept(Diagnostic.warning(file, where[0], column, "column " + header[i] + " maps to no flight-data key of"
                        + " the model: its values are ignored", header[i]));
            }
        }
        if (!seen.containsKey(STATE)) {
            problems.add(Diagnostic.error(file, where[0], 1, "the CSV header has no state column", STATE));
        }
        if (!problems.isEmpty()) {
            throw new ModelException(problems);
        }
        return header;
    }

    private static Row row(ModelHandler handler, CSVRecord record, int[] where, String[] header, int stateCol, int timeCol,
            String file, List<String> ids) {
        int line = where[0];
        if (record.size() != header.length) {
            throw new ModelException(Diagnostic.error(file, line, 1, "row has " + record.size() + " cells, the header "
                    + header.length, "row " + record.getRecordNumber()));
        }
        Map<String, Double> sample = new HashMap<>();
        Double time = null;
        for (int i = 0; i < header.length; i++) {
            String cell = record.get(i).strip();
            if (i == stateCol || cell.isEmpty()) {
                continue;
            }
            if (!NUMBER.matcher(cell).matches()) {
                throw new ModelException(Diagnostic.error(file, line, where[i + 1], "not a number: " + cell
                        + " (want a decimal number such as -12.5 or 1e-3)", header[i]));
            }
            double value = Double.parseDouble(cell);
            if (Double.isInfinite(value)) {
                throw new ModelException(Diagnostic.error(file, line, where[i + 1], "number out of range: " + cell, header[i]));
            }
            if (i == timeCol) {
                time = value;
            } else {
                sample.put(header[i], value);
            }
        }
        String state = record.get(stateCol).strip();
        ConstraintEvaluator.MarginResult evaluated;
        try {
            evaluated = handler.evaluator().evaluateMargins(state, sample);
        } catch (ModelException e) {
            Diagnostic d = e.diagnostics().get(0);
            throw new ModelException(Diagnostic.error(file, line, where[stateCol + 1], d.message(), d.element()));
        }
        Set<String> applicable = handler.evaluator().constraints().stream()
                .filter(c -> c.states().isEmpty() || c.states().contains(state)).map(ConstraintEvaluator.Compiled::id)
                .collect(java.util.stream.Collectors.toSet());
        ConstraintEvaluator.Result r = evaluated.verdicts();
        Map<String, Verdict> verdicts = new LinkedHashMap<>();
        for (String id : ids) {
            verdicts.put(id, r.failed().contains(id) ? Verdict.FAILED : r.undefined().contains(id) ? Verdict.UNDEFINED
                    : applicable.contains(id) ? Verdict.OK : Verdict.NOT_APPLICABLE);
        }
        return new Row(line, time, state, verdicts, evaluated.margins());
    }

    /** A constraint that applied to some samples and was undefined on every one of them checks nothing. */
    private static void undefinedEverywhere(List<Row> rows, List<String> ids, String file, Consumer<Diagnostic> warn) {
        for (String id : ids) {
            long applied = rows.stream().filter(r -> r.verdicts().get(id) != Verdict.NOT_APPLICABLE).count();
            long undefined = rows.stream().filter(r -> r.verdicts().get(id) == Verdict.UNDEFINED).count();
            if (applied > 0 && undefined == applied) {
                warn.accept(Diagnostic.warning(file, 0, 0, "constraint " + id + " is undefined on every sample where it applies ("
                        + applied + "): a key it needs is missing from the log, or it is undefined for every value", id));
            }
        }
    }

    /**
     * Each sample's verdicts and margins: CSV ({@code line,time,state,<id>...,<id>.margin...}, a margin cell empty
     * where the constraint is undefined or does not apply) or, for a {@code .json} file, a JSON array.
     */
    private static void writePerSample(Path target, List<Row> rows, List<String> ids) {
        try (Writer w = Files.newBufferedWriter(target, StandardCharsets.UTF_8)) {
            if (target.getFileName().toString().toLowerCase(java.util.Locale.ROOT).endsWith(".json")) {
                ArrayNode array = ModelHandler.JSON.createArrayNode();
                for (Row r : rows) {
                    ObjectNode n = array.addObject();
                    n.put("line", r.line());
                    n.put("time", r.time());
                    n.put("state", r.state());
                    ObjectNode verdicts = n.putObject("verdicts");
                    r.verdicts().forEach((id, v) -> verdicts.put(id, v.text));
                    ObjectNode margins = n.putObject("margins");
                    r.margins().forEach(margins::put);
                }
                w.write(array.toPrettyString());
                w.write("\n");
                return;
            }
            List<String> columns = new ArrayList<>(List.of("line", TIME, STATE));
            columns.addAll(ids);
            ids.forEach(id -> columns.add(id + ".margin"));
            try (CSVPrinter csv = new CSVPrinter(w, CSVFormat.RFC4180.builder().setRecordSeparator("\n").get())) {
                csv.printRecord(columns);
                for (Row r : rows) {
                    List<Object> cells = new ArrayList<>(List.of(r.line(), r.time() == null ? "" : r.time(), r.state()));
                    r.verdicts().values().forEach(v -> cells.add(v.text));
                    ids.forEach(id -> cells.add(r.margins().get(id) == null ? "" : r.margins().get(id)));
                    csv.printRecord(cells);
                }
            }
        } catch (IOException e) {
            throw new ModelException(Diagnostic.error(target.toString(), 0, 0, "cannot write the per-sample verdicts: "
                    + KeyMapping.ioReason(target, e), "--per-sample"));
        }
    }

    /**
     * Per state: samples seen and, per constraint, how many failed and how many were undefined; with {@code least},
     * each constraint's smallest margin too.
     */
    private static void printPerState(List<Row> rows, boolean json, @Nullable MarginSummary least, PrintStream out) {
        Map<String, int[]> samples = new LinkedHashMap<>();
        Map<String, Map<String, int[]>> counts = new LinkedHashMap<>();
        for (Row r : rows) {
            samples.computeIfAbsent(r.state(), k -> new int[1])[0]++;
            Map<String, int[]> perState = counts.computeIfAbsent(r.state(), k -> new TreeMap<>(EvalLog::byConstraintOrder));
            r.verdicts().forEach((id, v) -> {
                if (v == Verdict.FAILED) {
                    perState.computeIfAbsent(id, k -> new int[2])[0]++;
                } else if (v == Verdict.UNDEFINED) {
                    perState.computeIfAbsent(id, k -> new int[2])[1]++;
                }
            });
        }
        if (json) {
            ArrayNode array = ModelHandler.JSON.createArrayNode();
            for (var e : samples.entrySet()) {
                ObjectNode row = array.addObject();
                row.put("state", e.getKey());
                row.put("samples", e.getValue()[0]);
                ObjectNode failed = row.putObject("failed");
                ObjectNode undefined = row.putObject("undefined");
                counts.get(e.getKey()).forEach((id, c) -> {
                    if (c[0] > 0) {
                        failed.put(id, c[0]);
                    }
                    if (c[1] > 0) {
                        undefined.put(id, c[1]);
                    }
                });
                if (least != null) {
                    row.set("min_margins", least.json(e.getKey()));
                }
            }
            out.println(array.toPrettyString());
            return;
        }
        out.println(String.format("%-30s %8s  %s", "state", "samples", "violated constraints (samples) / undefined"));
        for (var e : samples.entrySet()) {
            List<String> failed = new ArrayList<>();
            List<String> undefined = new ArrayList<>();
            counts.get(e.getKey()).forEach((id, c) -> {
                if (c[0] > 0) {
                    failed.add(id + "(" + c[0] + ")");
                }
                if (c[1] > 0) {
                    undefined.add(id + "(" + c[1] + ")");
                }
            });
            out.println(String.format("%-30s %8d  %s%s", e.getKey(), e.getValue()[0], failed.isEmpty() ? "-" : String.join(" ", failed),
                    undefined.isEmpty() ? "" : " / undefined " + String.join(" ", undefined)));
        }
        if (least != null) {
            out.println();
            least.print(out);
        }
    }

    /** C2 before C10: ids compare by their prefix, then numerically. */
    private static int byConstraintOrder(String a, String b) {
        String pa = a.replaceAll("\\d+$", "");
        String pb = b.replaceAll("\\d+$", "");
        if (pa.equals(pb) && !pa.equals(a) && !pb.equals(b)) {
            return Long.compare(Long.parseLong(a.substring(pa.length())), Long.parseLong(b.substring(pb.length())));
        }
        return a.compareTo(b);
    }
}
