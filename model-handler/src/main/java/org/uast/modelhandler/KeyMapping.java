package org.uast.modelhandler;

import java.io.IOException;
import java.nio.charset.CharacterCodingException;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.ArrayList;
import java.util.LinkedHashMap;
import java.util.List;
import java.util.Map;

import org.jspecify.annotations.Nullable;

/**
 * Flight-data keys mapped by hand onto attributes of a model that does not apply the UAS structural profile (a
 * third-party model): {@code --map UAV.airspeed=ArduPlane.airspeed} or a mapping file with one such line each
 * ({@code #} starts a comment). The key's value then fills that attribute, exactly as a stereotype mapping would.
 *
 * @param entries in the order given; a key given twice is an error
 */
public record KeyMapping(List<Entry> entries) {
    /** The option name used as the "file" of problems in a {@code --map} value. */
    static final String OPTION = "--map";

    /** One key mapped onto {@code className.attribute}, with where it was written. */
    public record Entry(String key, String className, String attribute, String file, int line, int column) {
    }

    public static final KeyMapping NONE = new KeyMapping(List.of());

    /** Parses the {@code --map} values and then the mapping file's lines; every problem is thrown at once. */
    public static KeyMapping parse(List<String> options, @Nullable Path file) {
        List<Diagnostic> problems = new ArrayList<>();
        Map<String, Entry> byKey = new LinkedHashMap<>();
        for (String option : options) {
            add(option, OPTION, 0, 1, byKey, problems);
        }
        if (file != null) {
            String name = file.toString();
            List<String> lines;
            try {
                lines = Files.readAllLines(file);
            } catch (IOException e) {
                throw new ModelException(Diagnostic.error(name, 0, 0, "cannot read the mapping file: " + ioReason(file, e), name));
            }
            for (int i = 0; i < lines.size(); i++) {
                String text = lines.get(i);
                int hash = text.indexOf('#');
                String entry = (hash < 0 ? text : text.substring(0, hash)).strip();
                if (!entry.isEmpty()) {
                    add(entry, name, i + 1, text.indexOf(entry.charAt(0)) + 1, byKey, problems);
                }
            }
        }
        if (!problems.isEmpty()) {
            throw new ModelException(problems);
        }
        return new KeyMapping(List.copyOf(byKey.values()));
    }

    private static void add(String text, String file, int line, int column, Map<String, Entry> byKey, List<Diagnostic> problems) {
        int eq = text.indexOf('=');
        String key = eq < 0 ? "" : text.substring(0, eq).strip();
        String target = eq < 0 ? "" : text.substring(eq + 1).strip();
        int dot = target.lastIndexOf('.');
        if (key.isEmpty() || dot <= 0 || dot == target.length() - 1) {
            problems.add(Diagnostic.error(file, line, column, "expected KEY=Class.attribute, e.g. UAV.airspeed=ArduPlane.airspeed,"
                    + " got " + text, text));
            return;
        }
        Entry entry = new Entry(key, target.substring(0, dot), target.substring(dot + 1), file, line, column);
        Entry first = byKey.putIfAbsent(key, entry);
        if (first != null) {
            problems.add(Diagnostic.error(file, line, column, "key " + key + " is mapped twice, first at "
                    + new Diagnostic(Diagnostic.Severity.ERROR, first.file(), first.line(), first.column(), "", "").position(), key));
        }
    }

    /** Why a file cannot be read, in words (never an exception class name). */
    static String ioReason(Path file, IOException e) {
        if (Files.isDirectory(file)) {
            return "it is a directory";
        }
        if (!Files.exists(file)) {
            return "no such file";
        }
        if (e instanceof CharacterCodingException) {
            return "not UTF-8 text (a binary file?)";
        }
        return e.getMessage() == null ? "read error" : e.getMessage();
    }
}
