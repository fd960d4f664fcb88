// The udpm URL options that Debian's LCM-Java (1.3.1) ignores, applied to an lcm.lcm.LCM after it
// opened the URL. Its UDPMulticastProvider reads only `ttl` and never sizes its socket's receive
// buffer, so the socket gets net.core.rmem_default (208 kB here): less than one 300 kB CAMERA
// frame, whose five 64 kB fragments then overflow it whenever the receive thread is busy, and
// lcm-spy sees a fraction of the frames. `recv_buf_size=BYTES` (the option the C library reads)
// is applied here with setReceiveBufferSize; the kernel caps it at net.core.rmem_max, which is
// global (read-only inside a network namespace).
import java.lang.reflect.Field;
import java.net.DatagramSocket;
import java.util.List;
import lcm.lcm.LCM;

public final class PcvpcLcmUrl {
  private PcvpcLcmUrl() {}

  /** The value of `key` in the URL's query (`?a=1&b=2`), or null. */
  static String option(String url, String key) {
    int q = url.indexOf('?');
    if (q < 0) return null;
    for (String kv : url.substring(q + 1).split("&")) {
      int eq = kv.indexOf('=');
      if (eq > 0 && kv.substring(0, eq).equals(key)) return kv.substring(eq + 1);
    }
    return null;
  }

  /**
   * Sizes the receive buffer of every udpm socket of `lcm` as the URL's recv_buf_size says (a
   * no-op without it). Returns the size the socket reports afterwards [bytes], or -1 without the
   * option; prints one line saying what was asked and granted, and a warning when
   * net.core.rmem_max capped it.
   */
  public static int applyRecvBufSize(LCM lcm, String url) throws ReflectiveOperationException {
    String value = option(url, "recv_buf_size");
    if (value == null || !url.startsWith("udpm://")) return -1;
    int requested = Integer.parseInt(value);
    Field providers = LCM.class.getDeclaredField("providers");
    providers.setAccessible(true);
    int granted = -1;
    for (Object p : (List<?>) providers.get(lcm)) {
      Field sockField;
      try {
        sockField = p.getClass().getDeclaredField("sock");
      } catch (NoSuchFieldException e) {
        continue;  // not a udpm provider
      }
      sockField.setAccessible(true);
      DatagramSocket sock = (DatagramSocket) sockField.get(p);
      try {
        sock.setReceiveBufferSize(requested);
        granted = sock.getReceiveBufferSize();
      } catch (java.net.SocketException e) {
        System.err.println("LCM-Java: cannot size the receive buffer: " + e.getMessage());
      }
    }
    if (granted < 0) return -1;
    System.err.println("LCM-Java: receive buffer " + requested + " bytes requested, " + granted
        + " granted (recv_buf_size)");
    if (granted < requested) {
      System.err.println("LCM-Java: the kernel capped the receive buffer at net.core.rmem_max; "
          + "large messages (CAMERA) may be lost. Raise it: sudo sysctl -w net.core.rmem_max="
          + requested);
    }
    return granted;
  }
}
