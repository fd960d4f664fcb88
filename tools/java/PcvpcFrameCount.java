// java -cp lcm.jar:pcvpc_lcmtypes.jar:DIR PcvpcFrameCount URL CHANNEL SECONDS
// Subscribes to CHANNEL on URL as ./pcvpc spy does (lcm.lcm.LCM, the URL's recv_buf_size applied
// by PcvpcLcmUrl), prints "subscribed" on stderr, decodes every message with the project's types
// (as lcm-spy does, by fingerprint) for SECONDS, then prints "received N decoded M".
import java.io.IOException;
import java.lang.reflect.Field;
import java.util.HashMap;
import java.util.Map;
import java.util.concurrent.atomic.AtomicLong;
import lcm.lcm.LCM;
import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMSubscriber;

public final class PcvpcFrameCount {
  private PcvpcFrameCount() {}

  public static void main(String[] args) throws Exception {
    if (args.length != 3) {
      System.err.println("usage: PcvpcFrameCount URL CHANNEL SECONDS");
      System.exit(2);
    }
    final String url = args[0];
    final String channel = args[1];
    final double seconds = Double.parseDouble(args[2]);
    final Map<Long, Class<?>> byFingerprint = new HashMap<>();
    for (String name : new String[] {"image_t", "imu_t", "tag_detection_t"}) {
      Class<?> cls = Class.forName("pcvpc." + name);
      Field f = cls.getField("LCM_FINGERPRINT");
      byFingerprint.put(f.getLong(null), cls);
    }
    final AtomicLong received = new AtomicLong();
    final AtomicLong decoded = new AtomicLong();
    LCM lcm = new LCM(url);
    PcvpcLcmUrl.applyRecvBufSize(lcm, url);
    lcm.subscribe("^" + channel + "$", new LCMSubscriber() {
      @Override
      public void messageReceived(LCM l, String ch, LCMDataInputStream in) {
        received.incrementAndGet();
        try {
          long fp = in.readLong();
          in.reset();
          Class<?> cls = byFingerprint.get(fp);
          if (cls != null) {
            cls.getConstructor(java.io.DataInput.class).newInstance(in);
            decoded.incrementAndGet();
          }
        } catch (IOException | ReflectiveOperationException e) {
          // counted as received, not decoded
        }
      }
    });
    System.err.println("subscribed");
    Thread.sleep((long) (seconds * 1000));
    System.out.println("received " + received.get() + " decoded " + decoded.get());
    System.exit(0);  // without lcm.close(): its reader thread would report the closed socket
  }
}
