// java -cp lcm.jar:jchart2d.jar:pcvpc_lcmtypes.jar:DIR PcvpcSpy --lcm-url=URL  (./pcvpc spy)
// lcm-spy (lcm.spy.Spy, unchanged) with the URL's recv_buf_size applied to its socket, which
// Debian's LCM-Java ignores (PcvpcLcmUrl): without it lcm-spy sees a fraction of the CAMERA frames.
import java.lang.reflect.Field;
import lcm.lcm.LCM;
import lcm.spy.Spy;

public final class PcvpcSpy {
  private PcvpcSpy() {}

  /** Opens lcm-spy on `url` and sizes its receive buffer; returns it. */
  public static Spy start(String url) throws Exception {
    Spy spy = new Spy(url);
    Field lcmField = Spy.class.getDeclaredField("lcm");
    lcmField.setAccessible(true);
    PcvpcLcmUrl.applyRecvBufSize((LCM) lcmField.get(spy), url);
    return spy;
  }

  public static void main(String[] args) throws Exception {
    String url = null;
    for (int i = 0; i < args.length; ++i) {
      if (args[i].startsWith("--lcm-url=")) {
        url = args[i].substring("--lcm-url=".length());
      } else if ((args[i].equals("--lcm-url") || args[i].equals("-l")) && i + 1 < args.length) {
        url = args[++i];
      } else {
        System.err.println("usage: PcvpcSpy [--lcm-url=URL]");
        System.exit(2);
      }
    }
    if (url == null) url = System.getenv("LCM_DEFAULT_URL");
    start(url);
  }
}
