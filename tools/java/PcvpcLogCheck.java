// java -cp lcm.jar:pcvpc_lcmtypes.jar:DIR PcvpcLogCheck JAR LOG
// Decodes every event of an LCM log with the classes of the project's types jar (as lcm-spy
// does: by the 8-byte fingerprint), prints per-channel counts, and exits 1 if any event of a
// non-LCM channel cannot be decoded.
import java.io.*;
import java.lang.reflect.*;
import java.util.*;
import java.util.jar.*;
import lcm.logging.Log;

public class PcvpcLogCheck {
  public static void main(String[] args) throws Exception {
    if (args.length != 2) {
      System.err.println("usage: PcvpcLogCheck TYPES_JAR LOG");
      System.exit(2);
    }
    Map<Long, Class<?>> byFingerprint = new HashMap<>();
    try (JarFile jar = new JarFile(args[0])) {
      for (Enumeration<JarEntry> e = jar.entries(); e.hasMoreElements();) {
        String name = e.nextElement().getName();
        if (!name.endsWith(".class") || name.contains("$")) continue;
        Class<?> cls = Class.forName(name.replace('/', '.').replace(".class", ""));
        Field f = cls.getField("LCM_FINGERPRINT");
        byFingerprint.put(f.getLong(null), cls);
      }
    }
    Log log = new Log(args[1], "r");
    Map<String, int[]> counts = new TreeMap<>();  // channel -> {decoded, failed}
    while (true) {
      Log.Event ev;
      try {
        ev = log.readNext();
      } catch (EOFException eof) {
        break;
      }
      int[] c = counts.computeIfAbsent(ev.channel, k -> new int[2]);
      if (ev.channel.startsWith("LCM_")) continue;  // LCM's own self-test packets
      boolean ok = false;
      if (ev.data.length >= 8) {
        long fp = new DataInputStream(new ByteArrayInputStream(ev.data)).readLong();
        Class<?> cls = byFingerprint.get(fp);
        if (cls != null) {
          try {
            cls.getConstructor(byte[].class).newInstance((Object) ev.data);
            ok = true;
          } catch (InvocationTargetException ex) {
            ok = false;
          }
        }
      }
      c[ok ? 0 : 1]++;
    }
    int failed = 0;
    for (Map.Entry<String, int[]> e : counts.entrySet()) {
      System.out.println(e.getKey() + " decoded " + e.getValue()[0] + " failed " + e.getValue()[1]);
      failed += e.getValue()[1];
    }
    System.out.println(failed == 0 ? "all events decoded" : failed + " events failed to decode");
    System.exit(failed == 0 ? 0 : 1);
  }
}
