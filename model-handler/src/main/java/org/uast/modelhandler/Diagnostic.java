package org.uast.modelhandler;

/**
 * One problem found in a model, a constraint file or a request, printed like jsoup's {@code ParseError}:
 * {@code <file:line:col>: message [element]} ({@code <file>: ...} when the position is unknown).
 *
 * @param severity whether the problem stops the model from being used
 * @param file     the file the problem is in (as given by the user), or a request name such as {@code sample}
 * @param line     1-based line, 0 when unknown
 * @param column   1-based column, 0 when unknown
 * @param message  what is wrong
 * @param element  the model element, constraint id or key concerned
 */
public record Diagnostic(Severity severity, String file, int line, int column, String message, String element) {

    /** How bad a problem is: an error makes {@code check} exit non-zero, a warning is a modelling smell. */
    public enum Severity { ERROR, WARNING }

    public static Diagnostic error(String file, int line, int column, String message, String element) {
        return new Diagnostic(Severity.ERROR, file, line, column, message, element);
    }

    public static Diagnostic warning(String file, int line, int column, String message, String element) {
        return new Diagnostic(Severity.WARNING, file, line, column, message, element);
    }

    public boolean isError() {
        return severity == Severity.ERROR;
    }

    /** {@code file:line:col}; an unknown column or line is left out, never printed as 0. */
    public String position() {
        return file + (line > 0 ? ":" + line + (column > 0 ? ":" + column : "") : "");
    }

    @Override
    public String toString() {
        return "<" + position() + ">: " + message + " [" + element + "]";
    }
}
