package org.uast.modelhandler;

import java.util.Map;

import javax.xml.parsers.ParserConfigurationException;
import javax.xml.parsers.SAXParser;
import javax.xml.parsers.SAXParserFactory;

import org.xml.sax.SAXException;

/**
 * The one XML parser set-up of the model handler. A model is a file a user downloads from someone else, so no
 * parser may read a DTD: DOCTYPE declarations are refused outright (there is then no way to declare an entity, so
 * neither external entities — local files, URLs — nor entity expansion bombs can occur, whatever the JDK's
 * default expansion limits are), and external entities and DTDs are switched off as well in case a parser ignores
 * the refusal feature.
 */
final class SafeXml {
    static final String DISALLOW_DOCTYPE = "http://apache.org/xml/features/disallow-doctype-decl";

    /** Features for every SAX parser: EMF's (through {@code XMLResource.OPTION_PARSER_FEATURES}) and our index's. */
    static final Map<String, Boolean> PARSER_FEATURES = Map.of(
            DISALLOW_DOCTYPE, Boolean.TRUE,
            "http://xml.org/sax/features/external-general-entities", Boolean.FALSE,
            "http://xml.org/sax/features/external-parameter-entities", Boolean.FALSE,
            "http://apache.org/xml/features/nonvalidating/load-external-dtd", Boolean.FALSE);

    /** What a refused DOCTYPE is reported as (our message, not the parser's localised one). */
    static final String DOCTYPE_REFUSED = "DOCTYPE declaration refused: a model needs no DTD, and its entities could"
            + " read local files or URLs";

    private SafeXml() {
    }

    /**
     * A namespace-aware SAX parser with every feature above except the DOCTYPE refusal, which the caller's
     * lexical handler does itself (at {@code startDTD}, before any declaration is read) so that it can report
     * the refusal in our words, positioned.
     */
    static SAXParser parserReportingDoctype() throws ParserConfigurationException, SAXException {
        SAXParserFactory f = SAXParserFactory.newInstance();
        f.setNamespaceAware(true);
        f.setXIncludeAware(false);
        for (var e : PARSER_FEATURES.entrySet()) {
            if (!e.getKey().equals(DISALLOW_DOCTYPE)) {
                f.setFeature(e.getKey(), e.getValue());
            }
        }
        return f.newSAXParser();
    }
}
