package org.uast.modelhandler;

import java.io.PrintStream;
import java.util.LinkedHashMap;
import java.util.Locale;
import java.util.Map;

import com.fasterxml.jackson.databind.node.ObjectNode;
import org.jspecify.annotations.Nullable;

/**
 * "How close did this flight come": per state and constraint, the smallest margin over a log's samples and the
 * line it was reached on ({@code eval-log --margins}). A constraint whose margin was undefined on every sample of
 * a state is listed with no margin.
 */
final class MarginSummary {
    /** The smallest margin (null while every one was undefined) and the log line of the first sample that had it. */
    private static final class Least {
        @Nullable Double margin;
        int line;
    }

    private final Map<String, Map<String, Least>> byState = new LinkedHashMap<>();

    void add(String state, int line, Map<String, @Nullable Double> margins) {
        Map<String, Least> perState = byState.computeIfAbsent(state, k -> new LinkedHashMap<>());
        margins.forEach((id, m) -> {
            Least least = perState.computeIfAbsent(id, k -> new Least());
            if (m != null && (least.margin == null || m < least.margin)) {
                least.margin = m;
                least.line = line;
            }
        });
    }

    /** {@code {"C1": {"margin": -0.2, "line": 7}, "C2": {"margin": null}, ...}} for one state. */
    ObjectNode json(String state) {
        ObjectNode out = ModelHandler.JSON.createObjectNode();
        byState.getOrDefault(state, Map.of()).forEach((id, least) -> {
            ObjectNode n = out.putObject(id);
            n.put("margin", least.margin);
            if (least.margin != null) {
                n.put("line", least.line);
            }
        });
        return out;
    }

    /** One line per state: each constraint's smallest margin, violated ones (negative) first, the closest first. */
    void print(PrintStream out) {
        out.println(String.format("%-30s  %s", "state", "smallest margin per constraint (log line); < 0 violated"));
        byState.forEach((state, perState) -> {
            StringBuilder line = new StringBuilder();
            perState.entrySet().stream()
                    .sorted((a, b) -> Double.compare(orLast(a.getValue().margin), orLast(b.getValue().margin)))
                    .forEach(e -> line.append(' ').append(e.getKey()).append('=')
                            .append(e.getValue().margin == null ? "undefined"
                                    : String.format(Locale.ROOT, "%.4g(%d)", e.getValue().margin, e.getValue().line)));
            out.println(String.format("%-30s %s", state, line));
        });
    }

    private static double orLast(@Nullable Double margin) {
        return margin == null ? Double.POSITIVE_INFINITY : margin;
    }
}
