package org.uast.modelhandler;

import java.io.IOException;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.List;
import java.util.Map;

import org.eclipse.emf.common.util.URI;
import org.eclipse.emf.ecore.EObject;
import org.eclipse.emf.ecore.resource.Resource;
import org.eclipse.emf.ecore.resource.ResourceSet;
import org.eclipse.emf.ecore.resource.impl.ResourceSetImpl;
import org.eclipse.emf.ecore.util.EcoreUtil;
import org.eclipse.emf.ecore.xmi.XMIException;
import org.eclipse.emf.ecore.xmi.XMLResource;
import org.eclipse.uml2.uml.UMLPackage;
import org.eclipse.uml2.uml.resource.UMLResource;
import org.eclipse.uml2.uml.resources.util.UMLResourcesUtil;
import org.jspecify.annotations.Nullable;

/**
 * The one EMF set-up of the model handler: a ResourceSet with UML2's standalone registries (packages, factories,
 * content handlers, pathmaps) in its own registry, the legacy UML2 3.0.0 namespace mapped onto the current
 * metamodel, and a line index of every loaded file so that problems name file, line and element.
 */
final class ModelSet {
    /** The namespace of Papyrus models saved with UML2 3.x (Eclipse Indigo/Juno), e.g. the published models. */
    static final String UML2_3_NS_URI = "http://www.eclipse.org/uml2/3.0.0/UML";

    private final ResourceSet resourceSet = new ResourceSetImpl();
    private final Map<URI, XmiIndex> indexes = new java.util.HashMap<>();

    ModelSet() {
        UMLResourcesUtil.init(resourceSet);
        // The OCL standard library for the UML binding, registered in this ResourceSet (no OSGi, no plug-in registry).
        org.eclipse.ocl.uml.OCL.initialize(resourceSet);
        // The 3.0.0 content handler migrates such files on load; the mapping covers references written with it.
        resourceSet.getPackageRegistry().put(UML2_3_NS_URI, UMLPackage.eINSTANCE);
        resourceSet.getResourceFactoryRegistry().getExtensionToFactoryMap()
                .put(UMLResource.FILE_EXTENSION, UMLResource.Factory.INSTANCE);
        // Every file EMF reads, the model and the profiles it references, goes through the hardened parser.
        resourceSet.getLoadOptions().put(XMLResource.OPTION_PARSER_FEATURES, SafeXml.PARSER_FEATURES);
    }

    ResourceSet resourceSet() {
        return resourceSet;
    }

    /** Loads a UML file; malformed XML and unknown elements come back as diagnostics, with line and column. */
    Resource load(Path file, List<Diagnostic> problems) {
        String name = file.toString();
        if (!Files.isRegularFile(file)) {
            throw new ModelException(Diagnostic.error(name, 0, 0, "file not found", name));
        }
        URI uri = URI.createFileURI(file.toAbsolutePath().normalize().toString());
        // Our own pass first: a DOCTYPE is refused in our words before EMF sees the file.
        Diagnostic refusal = index(uri).doctypeRefusal(name);
        if (refusal != null) {
            problems.add(refusal);
            throw new ModelException(problems);
        }
        Resource resource;
        try {
            resource = resourceSet.getResource(uri, true);
        } catch (RuntimeException e) {
            // The XML parser stops at the first fatal error: report that one, positioned, and give up on the file.
            problems.add(fromLoadFailure(name, e));
            throw new ModelException(problems);
        }
        for (Resource.Diagnostic d : resource.getErrors()) {
            problems.add(Diagnostic.error(displayName(d.getLocation(), name), d.getLine(), d.getColumn(),
                    cleanMessage(d.getMessage()), elementOf(d)));
        }
        return resource;
    }

    /** Loads every referenced file and reports references that point nowhere (a missing profile, a bad href). */
    void resolveAll(String modelFile, List<Diagnostic> problems) {
        EcoreUtil.resolveAll(resourceSet);
        for (Resource r : List.copyOf(resourceSet.getResources())) {
            Diagnostic refusal = r.getURI().isFile() ? index(r.getURI()).doctypeRefusal(r.getURI().toFileString()) : null;
            if (refusal != null) {
                // EMF's parser refused it too (its features forbid a DOCTYPE); this says so in our words.
                problems.add(refusal);
                continue;
            }
            if (r.getContents().isEmpty()) {
                // A file that could not be opened at all: reported through the references to it, below.
                continue;
            }
            for (Resource.Diagnostic d : r.getErrors()) {
                String file = displayName(d.getLocation(), r.getURI().toFileString());
                Diagnostic diag = Diagnostic.error(file, d.getLine(), d.getColumn(), cleanMessage(d.getMessage()),
                        elementOf(d));
                if (!problems.contains(diag)) {
                    problems.add(diag);
                }
            }
        }
        Map<EObject, java.util.Collection<org.eclipse.emf.ecore.EStructuralFeature.Setting>> unresolved =
                EcoreUtil.UnresolvedProxyCrossReferencer.find(resourceSet);
        for (var entry : unresolved.entrySet()) {
            URI proxy = ((org.eclipse.emf.ecore.InternalEObject) entry.getKey()).eProxyURI();
            for (var setting : entry.getValue()) {
                EObject owner = setting.getEObject();
                if (insideProfileApplication(owner)) {
                    // Papyrus applies its own profiles (Default, Deployment, ...) that are not shipped with a model;
                    // Loader.checkProfiles reports each one once.
                    continue;
                }
                Location at = locate(owner);
                problems.add(Diagnostic.error(at.file(modelFile), at.line(), at.column(),
                        "unresolvable reference " + setting.getEStructuralFeature().getName() + " -> " + proxy,
                        EObjects.label(owner)));
            }
        }
    }

    private static boolean insideProfileApplication(EObject o) {
        for (EObject e = o; e != null; e = e.eContainer()) {
            if (e instanceof org.eclipse.uml2.uml.ProfileApplication) {
                return true;
            }
        }
        return false;
    }

    /** Where an element was written: file, line and column of its start tag (0 when it was not read from a file). */
    Location locate(EObject element) {
        Resource r = element.eResource();
        if (r == null) {
            return Location.UNKNOWN;
        }
        XmiIndex index = index(r.getURI());
        String id = r instanceof org.eclipse.emf.ecore.xmi.XMLResource x ? x.getID(element) : null;
        int[] lc = index.position(id);
        return new Location(r.getURI().isFile() ? r.getURI().toFileString() : r.getURI().toString(), lc[0], lc[1]);
    }

    /** The start tag (qualified name, namespace URI) written for an element, or null when unknown. */
    String[] tagOf(EObject element) {
        Resource r = element.eResource();
        if (r == null) {
            return null;
        }
        String id = r instanceof org.eclipse.emf.ecore.xmi.XMLResource x ? x.getID(element) : null;
        return index(r.getURI()).tag(id);
    }

    private XmiIndex index(URI uri) {
        return indexes.computeIfAbsent(uri, XmiIndex::of);
    }

    /** A position in a file. */
    record Location(String path, int line, int column) {
        static final Location UNKNOWN = new Location("", 0, 0);

        String file(String fallback) {
            return path.isEmpty() ? fallback : path;
        }
    }

    private static Diagnostic fromLoadFailure(String file, RuntimeException e) {
        Throwable cause = e;
        while (cause.getCause() != null && !(cause instanceof org.xml.sax.SAXParseException)
                && !(cause instanceof XMIException)) {
            cause = cause.getCause();
        }
        if (cause instanceof org.xml.sax.SAXParseException sax) {
            return Diagnostic.error(file, sax.getLineNumber(), sax.getColumnNumber(),
                    "malformed XML: " + sax.getMessage(), file);
        }
        if (cause instanceof XMIException x) {
            return Diagnostic.error(file, x.getLine(), x.getColumn(), cleanMessage(x.getMessage()), file);
        }
        if (cause instanceof IOException || cause.getCause() instanceof IOException) {
            return Diagnostic.error(file, 0, 0, "cannot read: " + cause.getMessage(), file);
        }
        return Diagnostic.error(file, 0, 0, "cannot load: " + cause, file);
    }

    private static String displayName(String location, String fallback) {
        if (location == null || location.isEmpty()) {
            return fallback;
        }
        URI uri = URI.createURI(location);
        return uri.isFile() ? uri.toFileString() : location;
    }

    private static String elementOf(Resource.Diagnostic d) {
        String message = d.getMessage() == null ? "" : d.getMessage();
        java.util.regex.Matcher m = java.util.regex.Pattern.compile("'([^']+)'").matcher(message);
        return m.find() ? m.group(1) : "document";
    }

    private static String cleanMessage(String message) {
        if (message == null) {
            return "unknown load error";
        }
        // EMF appends "(file, line, column)"; the diagnostic carries those already.
        return message.replaceAll("\\s*\\([^()]*, \\d+, \\d+\\)$", "").trim();
    }

    /**
     * Line and column of each xmi:id's start tag, from one SAX pass over the file with the hardened parser, and
     * where the file declares a DOCTYPE (refused: the pass stops there).
     */
    static final class XmiIndex {
        private static final int[] NOWHERE = {0, 0};
        private final Map<String, int[]> positions;
        private final Map<String, String[]> tags;
        private final int @Nullable [] doctype;

        private XmiIndex(Map<String, int[]> positions, Map<String, String[]> tags, int @Nullable [] doctype) {
            this.positions = positions;
            this.tags = tags;
            this.doctype = doctype;
        }

        /** The element name and namespace URI of the start tag with this xmi:id, or null. */
        String @Nullable [] tag(@Nullable String id) {
            return id == null ? null : tags.get(id);
        }

        /** The refusal of the file's DOCTYPE declaration, or null when it has none. */
        @Nullable Diagnostic doctypeRefusal(String file) {
            return doctype == null ? null : Diagnostic.error(file, doctype[0], doctype[1], SafeXml.DOCTYPE_REFUSED, "DOCTYPE");
        }

        /** Thrown at a DOCTYPE declaration, before the parser reads any of it. */
        private static final class DoctypeFound extends org.xml.sax.SAXException {
            private static final long serialVersionUID = 1L;
        }

        static XmiIndex of(URI uri) {
            Map<String, int[]> positions = new java.util.HashMap<>();
            Map<String, String[]> tags = new java.util.HashMap<>();
            if (!uri.isFile()) {
                return new XmiIndex(positions, tags, null);
            }
            int[][] doctype = {null};
            var handler = new org.xml.sax.ext.DefaultHandler2() {
                private org.xml.sax.@Nullable Locator locator;

                @Override
                public void setDocumentLocator(org.xml.sax.Locator locator) {
                    this.locator = locator;
                }

                @Override
                public void startDTD(String name, String publicId, String systemId) throws org.xml.sax.SAXException {
                    doctype[0] = locator == null ? new int[] {0, 0} : new int[] {locator.getLineNumber(), locator.getColumnNumber()};
                    throw new DoctypeFound();
                }

                @Override
                public void startElement(String ns, String local, String qName, org.xml.sax.Attributes atts) {
                    String id = atts.getValue("http://schema.omg.org/spec/XMI/2.1", "id");
                    if (id == null) {
                        id = atts.getValue("http://www.omg.org/spec/XMI/20131001", "id");
                    }
                    if (id == null) {
                        id = atts.getValue("http://www.omg.org/XMI", "id");
                    }
                    if (id != null && locator != null) {
                        positions.put(id, new int[] {locator.getLineNumber(), locator.getColumnNumber()});
                        tags.put(id, new String[] {qName, ns});
                    }
                }
            };
            try {
                javax.xml.parsers.SAXParser parser = SafeXml.parserReportingDoctype();
                parser.setProperty("http://xml.org/sax/properties/lexical-handler", handler);
                parser.parse(new java.io.File(uri.toFileString()), handler);
            } catch (Exception e) {
                // A DOCTYPE is recorded above; a file EMF could not parse is reported by the loader, and its
                // positions are then simply unknown.
            }
            return new XmiIndex(positions, tags, doctype[0]);
        }

        int[] position(@Nullable String id) {
            return id == null ? NOWHERE : positions.getOrDefault(id, NOWHERE);
        }
    }
}
