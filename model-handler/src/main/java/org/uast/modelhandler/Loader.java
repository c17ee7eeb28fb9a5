package org.uast.modelhandler;

import java.nio.file.Path;
import java.util.ArrayList;
import java.util.LinkedHashSet;
import java.util.List;
import java.util.Set;

import org.eclipse.emf.ecore.EObject;
import org.eclipse.emf.ecore.EReference;
import org.eclipse.emf.ecore.resource.Resource;
import org.eclipse.uml2.uml.Class;
import org.eclipse.uml2.uml.Classifier;
import org.eclipse.uml2.uml.Element;
import org.eclipse.uml2.uml.Event;
import org.eclipse.uml2.uml.CallEvent;
import org.eclipse.uml2.uml.Package;
import org.eclipse.uml2.uml.Profile;
import org.eclipse.uml2.uml.ProfileApplication;
import org.eclipse.uml2.uml.Property;
import org.eclipse.uml2.uml.StateMachine;
import org.eclipse.uml2.uml.Stereotype;
import org.eclipse.uml2.uml.Trigger;
import org.eclipse.uml2.uml.UMLPackage;

/**
 * Model Loader: reads a Papyrus {@code .uml} file with its profiles, standalone (no OSGi), into a {@link DomainModel}.
 * Problems that make the model unusable throw a {@link ModelException} listing every one of them.
 */
public final class Loader {
    private Loader() {
    }

    public static DomainModel load(Path modelFile) {
        ModelSet set = new ModelSet();
        List<Diagnostic> problems = new ArrayList<>();
        String file = modelFile.toString();
        Resource resource = set.load(modelFile, problems);
        if (problems.stream().anyMatch(Diagnostic::isError)) {
            throw new ModelException(problems);
        }
        set.resolveAll(file, problems);
        Package root = resource.getContents().stream().filter(Package.class::isInstance).map(Package.class::cast)
                .findFirst().orElseThrow(() -> new ModelException(
                        Diagnostic.error(file, 1, 1, "no UML package or model in the file", file)));
        checkProfiles(set, file, root, problems);
        checkStereotypeApplications(set, file, resource, problems);
        if (problems.stream().anyMatch(Diagnostic::isError)) {
            throw new ModelException(problems);
        }
        List<DomainModel.DomainClass> classes = new ArrayList<>();
        StateMachine machine = null;
        for (var it = root.eAllContents(); it.hasNext();) {
            EObject o = it.next();
            if (o.eClass() == UMLPackage.Literals.CLASS) {
                classes.add(domainClass((Class) o));
            } else if (o instanceof StateMachine sm && machine == null && sm.getSubmachineStates().isEmpty()) {
                machine = sm;
            }
        }
        checkDuplicateNames(set, file, classes, problems);
        if (machine == null) {
            throw new ModelException(Diagnostic.error(file, 0, 0, "the model has no state machine", root.getName()));
        }
        List<DomainModel.EventInfo> events = events(root, machine);
        if (problems.stream().anyMatch(Diagnostic::isError)) {
            throw new ModelException(problems);
        }
        return new DomainModel(file, root, List.copyOf(classes), machine, events, List.copyOf(problems), set, List.of());
    }

    /** A stereotype and every stereotype it specialises, nearest first. */
    static List<Stereotype> selfAndGenerals(Stereotype s) {
        Set<Stereotype> out = new LinkedHashSet<>();
        out.add(s);
        for (Classifier g : s.allParents()) {
            if (g instanceof Stereotype gs) {
                out.add(gs);
            }
        }
        return List.copyOf(out);
    }

    /** Names of the stereotypes applied to an element, in application order. */
    static List<String> stereotypeNames(Element e) {
        return e.getAppliedStereotypes().stream().map(Stereotype::getName).toList();
    }

    private static DomainModel.DomainClass domainClass(Class c) {
        List<Property> owned = new ArrayList<>();
        List<Property> ends = new ArrayList<>();
        for (Property p : c.getAllAttributes()) {
            (p.getAssociation() != null && p.getType() instanceof Class ? ends : owned).add(p);
        }
        List<Stereotype> stereotypes = c.getAppliedStereotypes();
        Set<String> ownNames = new java.util.HashSet<>();
        c.getAllAttributes().forEach(p -> ownNames.add(p.getName()));
        List<Property> provided = new ArrayList<>();
        for (Stereotype applied : stereotypes) {
            for (Property p : applied.getAllAttributes()) {
                boolean metaclassEnd = p.getName() == null || p.getName().startsWith("base_")
                        || p.getAssociation() instanceof org.eclipse.uml2.uml.Extension;
                if (!metaclassEnd && ownNames.add(p.getName())) {
                    provided.add(p);
                }
            }
        }
        return new DomainModel.DomainClass(c.getName(), c, List.copyOf(stereotypes), List.copyOf(owned),
                List.copyOf(provided), List.copyOf(ends));
    }

    /** Every event of the model, those that trigger a transition first (in trigger order), then the rest. */
    private static List<DomainModel.EventInfo> events(Package root, StateMachine machine) {
        Set<Event> triggered = new LinkedHashSet<>();
        for (var it = machine.eAllContents(); it.hasNext();) {
            if (it.next() instanceof Trigger t && t.getEvent() != null) {
                triggered.add(t.getEvent());
            }
        }
        Set<Event> all = new LinkedHashSet<>(triggered);
        for (var it = root.eAllContents(); it.hasNext();) {
            if (it.next() instanceof Event e) {
                all.add(e);
            }
        }
        List<DomainModel.EventInfo> out = new ArrayList<>();
        for (Event e : all) {
            String operation = e instanceof CallEvent ce && ce.getOperation() != null ? ce.getOperation().getName() : null;
            out.add(new DomainModel.EventInfo(eventName(e), e, stereotypeNames(e), operation, triggered.contains(e)));
        }
        return List.copyOf(out);
    }

    static String eventName(Event e) {
        if (e.getName() != null && !e.getName().isEmpty()) {
            return e.getName();
        }
        if (e instanceof CallEvent ce && ce.getOperation() != null) {
            return ce.getOperation().getName();
        }
        return EObjects.label(e);
    }

    private static void checkProfiles(ModelSet set, String file, Package root, List<Diagnostic> problems) {
        for (ProfileApplication pa : root.getAllProfileApplications()) {
            ModelSet.Location at = set.locate(pa);
            Profile profile = pa.getAppliedProfile();
            if (profile == null || profile.eIsProxy()) {
                org.eclipse.emf.common.util.URI proxy = profile == null ? null
                        : ((org.eclipse.emf.ecore.InternalEObject) profile).eProxyURI();
                org.eclipse.emf.common.util.URI profileFile = proxy == null ? null : proxy.trimFragment();
                String href = profileFile == null ? "nothing" : profileFile.isFile() ? profileFile.toFileString() : profileFile.toString();
                boolean fileExists = profileFile != null && profileFile.isFile()
                        && java.nio.file.Files.isRegularFile(Path.of(profileFile.toFileString()));
                String message = fileExists
                        ? "applied profile not found: " + href + " has no element with id " + proxy.fragment()
                                + " (the model was saved against another version of that profile)"
                        : "applied profile not found: " + href;
                // Stereotype applications of a missing profile fail to load, with their own error; a profile that
                // no element uses (Papyrus' own Default or Deployment profile) does no harm.
                problems.add(Diagnostic.warning(at.file(file), at.line(), at.column(), message, "profileApplication " + xmiId(pa)));
            } else if (!profile.isDefined()) {
                problems.add(Diagnostic.error(at.file(file), at.line(), at.column(),
                        "profile " + profile.getName() + " is not defined (no Ecore definition; define it in Papyrus)",
                        profile.getName()));
            }
        }
    }

    /** A stereotype application whose base_ reference is empty applies to nothing: a dangling application. */
    private static void checkStereotypeApplications(ModelSet set, String file, Resource resource, List<Diagnostic> problems) {
        for (EObject o : resource.getContents()) {
            if (o instanceof Element) {
                continue;
            }
            if (o instanceof org.eclipse.emf.ecore.xml.type.AnyType) {
                problems.add(unreadableStereotypeApplication(set, file, o));
                continue;
            }
            boolean hasBase = false;
            boolean bound = false;
            for (EReference r : o.eClass().getEAllReferences()) {
                if (r.getName().startsWith("base_")) {
                    hasBase = true;
                    bound |= o.eGet(r) != null;
                }
            }
            if (hasBase && !bound) {
                ModelSet.Location at = set.locate(o);
                problems.add(Diagnostic.warning(at.file(file), at.line(), at.column(),
                        "dangling stereotype application: " + o.eClass().getEPackage().getName() + ":" + o.eClass().getName()
                                + " applies to no element", o.eClass().getName() + " " + xmiId(o)));
            }
        }
    }

    /**
     * A top-level element EMF could not map to a stereotype (it keeps it as "any type"): either no loaded profile
     * has its namespace (the profile is missing) or the profile has no stereotype of that name.
     */
    private static Diagnostic unreadableStereotypeApplication(ModelSet set, String file, EObject o) {
        ModelSet.Location at = set.locate(o);
        String[] tag = set.tagOf(o);
        String qName = tag == null ? "?" : tag[0];
        String ns = tag == null ? "" : tag[1];
        String stereotype = qName.contains(":") ? qName.substring(qName.indexOf(':') + 1) : qName;
        org.eclipse.emf.ecore.EPackage p = set.resourceSet().getPackageRegistry().getEPackage(ns);
        String message = p == null
                ? "stereotype application " + qName + " cannot be read: no loaded profile has namespace " + ns
                        + " (is the profile file missing, or was the model saved against another version of it?)"
                : "unknown stereotype " + stereotype + ": profile " + p.getName() + " defines no such stereotype";
        return Diagnostic.error(at.file(file), at.line(), at.column(), message, qName + " " + xmiId(o));
    }

    private static void checkDuplicateNames(ModelSet set, String file, List<DomainModel.DomainClass> classes,
            List<Diagnostic> problems) {
        Set<String> names = new java.util.HashSet<>();
        for (DomainModel.DomainClass c : classes) {
            if (!names.add(c.name())) {
                ModelSet.Location at = set.locate(c.type());
                problems.add(Diagnostic.error(at.file(file), at.line(), at.column(),
                        "duplicate class name " + c.name(), c.name()));
            }
            Set<String> props = new java.util.HashSet<>();
            for (Property p : c.type().getOwnedAttributes()) {
                if (p.getName() != null && !props.add(p.getName())) {
                    ModelSet.Location at = set.locate(p);
                    problems.add(Diagnostic.error(at.file(file), at.line(), at.column(),
                            "duplicate property name " + p.getName() + " in class " + c.name(), c.name() + "::" + p.getName()));
                }
            }
        }
    }

    static String xmiId(EObject o) {
        return o.eResource() instanceof org.eclipse.emf.ecore.xmi.XMLResource x ? x.getID(o) : "";
    }
}
