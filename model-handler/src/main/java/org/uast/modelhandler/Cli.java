package org.uast.modelhandler;

import java.io.IOException;
import java.io.PrintStream;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;
import java.util.TreeMap;

import com.fasterxml.jackson.databind.node.ArrayNode;
import com.fasterxml.jackson.databind.node.ObjectNode;
import org.jspecify.annotations.Nullable;

/**
 * {@code java -jar model-handler.jar serve|check|eval-log --model M.uml --constraints C.ocl [--constraints D.ocl] [...]}.
 * {@code --constraints} may be repeated: the invariants of every file are read in order, ids unique across them.
 *
 * <ul>
 * <li>{@code check [--json]}: counts, the flattened machine and the lint findings; exit 1 on any error.</li>
 * <li>{@code eval-log --log F.csv [--json] [--margins]}: evaluates a CSV of samples (column {@code state},
 *     flight-data keys, optional {@code time}; an empty cell is a missing key) and prints violations per state;
 *     with {@code --margins}, also each constraint's smallest margin per state (see {@link MarginSummary}).</li>
 * <li>{@code serve}: the py4j gateway (see {@link Gateway#serve}).</li>
 * <li>{@code bench --samples N [--rebuild | --margins]}: (for bench/ocl_eval.py) evaluation throughput inside the
 *     JVM, with margins computed beside the verdicts under {@code --margins}.</li>
 * </ul>
 */
public final class Cli {
    private Cli() {
    }

    static final String USAGE = "usage: java -jar model-handler.jar serve|check|eval-log|bench --model M.uml"
            + " --constraints C.ocl [--constraints D.ocl ...] [--log F.csv] [--json] [--margins]";

    public static void main(String[] args) {
        int code;
        try {
            code = run(args, System.out, System.err);
        } catch (IOException e) {
            System.err.println("error: " + e.getMessage());
            code = 1;
        }
        if (code != Integer.MIN_VALUE) {
            System.exit(code);
        }
    }

    static int run(String[] args, PrintStream out, PrintStream err) throws IOException {
        if (args.length == 0 || !List.of("check", "eval-log", "serve", "bench").contains(args[0])) {
            err.println((args.length == 0 ? "" : "unknown command " + args[0] + "\n") + USAGE);
            return 2;
        }
        Map<String, String> opts = new HashMap<>();
        List<Path> constraints = new ArrayList<>();
        for (int i = 1; i < args.length; i++) {
            String a = args[i];
            if (!a.startsWith("--")) {
                err.println("unexpected argument " + a + "\n" + USAGE);
                return 2;
            }
            boolean flag = a.equals("--json") || a.equals("--rebuild") || a.equals("--margins");
            if (!flag && i + 1 >= args.length) {
                err.println("option " + a + " needs a value\n" + USAGE);
                return 2;
            }
            String value = flag ? "true" : args[++i];
            if (a.equals("--constraints")) {
                constraints.add(Path.of(value));
            } else if (opts.put(a.substring(2), value) != null) {
                err.println("option " + a + " given twice\n" + USAGE);
                return 2;
            }
        }
        if (!opts.containsKey("model") || constraints.isEmpty()) {
            err.println("--model and --constraints are required\n" + USAGE);
            return 2;
        }
        Path model = Path.of(opts.get("model"));
        boolean json = opts.containsKey("json");
        String command = args[0];
        if (command.equals("check")) {
            return check(model, constraints, json, out);
        }
        ModelHandler handler;
        try {
            handler = ModelHandler.open(model, constraints);
        } catch (ModelException e) {
            e.diagnostics().forEach(err::println);
            return 1;
        }
        switch (command) {
            case "eval-log" -> {
                if (!opts.containsKey("log")) {
                    err.println("eval-log needs --log F.csv");
                    return 2;
                }
                try {
                    return evalLog(handler, Path.of(opts.get("log")), json, opts.containsKey("margins") ? new MarginSummary() : null, out);
                } catch (ModelException e) {
                    e.diagnostics().forEach(err::println);
                    return 1;
                }
            }
            case "serve" -> {
                return Gateway.serve(handler, System.in);
            }
            case "bench" -> {
                return Bench.run(handler, constraints, Integer.parseInt(opts.getOrDefault("samples", "20000")),
                        opts.containsKey("rebuild"), opts.containsKey("margins"), Long.parseLong(opts.getOrDefault("seed", "1")), out);
            }
            default -> throw new IllegalStateException("unhandled command " + command);
        }
    }

    static int check(Path model, List<Path> constraints, boolean json, PrintStream out) {
        ModelHandler handler = null;
        List<Diagnostic> findings;
        try {
            handler = ModelHandler.open(model, constraints);
            findings = handler.lint();
        } catch (ModelException e) {
            findings = e.diagnostics();
        }
        boolean failed = findings.stream().anyMatch(Diagnostic::isError);
        if (json) {
            ObjectNode root = ModelHandler.checkJson(handler, findings);
            if (handler != null) {
                root.set("machine", ModelHandler.JSON.valueToTree(readTree(handler.describe())));
            }
            out.println(root.toPrettyString());
            return failed ? 1 : 0;
        }
        if (handler != null) {
            out.println("model " + model);
            ModelHandler.counts(handler).forEach((k, v) -> out.println(String.format("  %-22s %d", k, v)));
            ModelHandler.constraintsPerFile(handler).forEach((f, n) -> out.println(String.format("    %4d in %s", n, f)));
            out.println("flattened machine (initial " + handler.flat().initial() + "):");
            for (var e : handler.flat().bySource().entrySet()) {
                FlatMachine.FlatState s = handler.flat().state(e.getKey()).orElseThrow();
                out.println("  " + s.name() + (s.initial() ? " [initial]" : "") + (s.isFinal() ? " [final]" : ""));
                for (FlatMachine.FlatTransition t : e.getValue()) {
                    out.println("    --" + t.event() + "--> " + t.target() + (t.guard() == null ? "" : " [" + t.guard() + "]"));
                }
            }
        }
        out.println("findings: " + findings.stream().filter(Diagnostic::isError).count() + " errors, "
                + findings.stream().filter(d -> !d.isError()).count() + " warnings");
        findings.forEach(d -> out.println((d.isError() ? "error   " : "warning ") + d));
        return failed ? 1 : 0;
    }

    private static com.fasterxml.jackson.databind.JsonNode readTree(String json) {
        try {
            return ModelHandler.JSON.readTree(json);
        } catch (IOException e) {
            throw new IllegalStateException(e);
        }
    }

    /**
     * Per state: samples seen and, per constraint, how many failed and how many were undefined; with a
     * {@code margins} summary, each constraint's smallest margin too.
     */
    static int evalLog(ModelHandler handler, Path log, boolean json, @Nullable MarginSummary margins, PrintStream out)
            throws IOException {
        List<String> lines = Files.readAllLines(log);
        String file = log.toString();
        if (lines.isEmpty()) {
            throw new ModelException(Diagnostic.error(file, 1, 1, "empty CSV: expected a header with a state column", file));
        }
        String[] header = lines.get(0).split(",", -1);
        int stateCol = -1;
        for (int i = 0; i < header.length; i++) {
            header[i] = header[i].strip();
            if (header[i].equals("state")) {
                stateCol = i;
            }
        }
        if (stateCol < 0) {
            throw new ModelException(Diagnostic.error(file, 1, 1, "the CSV header has no state column", "state"));
        }
        Map<String, int[]> samples = new LinkedHashMap<>();
        Map<String, Map<String, int[]>> counts = new LinkedHashMap<>();
        for (int n = 1; n < lines.size(); n++) {
            String line = lines.get(n);
            if (line.isBlank()) {
                continue;
            }
            String[] cells = line.split(",", -1);
            if (cells.length != header.length) {
                throw new ModelException(Diagnostic.error(file, n + 1, 1, "row has " + cells.length + " cells, the header "
                        + header.length, "row " + n));
            }
            Map<String, Double> sample = new HashMap<>();
            for (int i = 0; i < cells.length; i++) {
                String cell = cells[i].strip();
                if (i == stateCol || header[i].equals("time") || cell.isEmpty()) {
                    continue;
                }
                try {
                    sample.put(header[i], Double.parseDouble(cell));
                } catch (NumberFormatException e) {
                    throw new ModelException(Diagnostic.error(file, n + 1, column(line, i), "not a number: " + cell, header[i]));
                }
            }
            String state = cells[stateCol].strip();
            ConstraintEvaluator.Result r;
            try {
                if (margins == null) {
                    r = handler.evaluator().evaluate(state, sample);
                } else {
                    ConstraintEvaluator.MarginResult m = handler.evaluator().evaluateMargins(state, sample);
                    r = m.verdicts();
                    margins.add(state, n + 1, m.margins());
                }
            } catch (ModelException e) {
                Diagnostic d = e.diagnostics().get(0);
                throw new ModelException(Diagnostic.error(file, n + 1, 1, d.message(), d.element()));
            }
            samples.computeIfAbsent(state, k -> new int[1])[0]++;
            Map<String, int[]> perState = counts.computeIfAbsent(state, k -> new TreeMap<>(Cli::byConstraintOrder));
            r.failed().forEach(id -> perState.computeIfAbsent(id, k -> new int[2])[0]++);
            r.undefined().forEach(id -> perState.computeIfAbsent(id, k -> new int[2])[1]++);
        }
        if (json) {
            ArrayNode rows = ModelHandler.JSON.createArrayNode();
            for (var e : samples.entrySet()) {
                ObjectNode row = rows.addObject();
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
                if (margins != null) {
                    row.set("min_margins", margins.json(e.getKey()));
                }
            }
            out.println(rows.toPrettyString());
            return 0;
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
        if (margins != null) {
            out.println();
            margins.print(out);
        }
        return 0;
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

    private static int column(String line, int cell) {
        int col = 1;
        for (int i = 0, c = 0; i < line.length() && c < cell; i++, col++) {
            if (line.charAt(i) == ',') {
                c++;
            }
        }
        return col;
    }
}
