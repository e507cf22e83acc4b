"""A meshcat server bound to the loopback interface only (run as ``python -m impctl.viz._server``).

meshcat's own server binds ZeroMQ to 127.0.0.1 but lets tornado's web server listen on
every interface (``Application.listen(port)`` with no address). This one passes the
address to both. It prints ``zmq_url=...`` and ``web_url=...`` lines (as meshcat's does)
and serves until it is terminated.
"""

from __future__ import annotations

import argparse
import ipaddress
import sys


def _make_bridge(host: str):
    import tornado.web
    from meshcat.servers import zmqserver as zs

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port, address=None, **kwargs):  # noqa: ARG002 - the address is fixed
            return super().listen(port, address=host, **kwargs)

    class LoopbackBridge(zs.ZMQWebSocketBridge):
        def make_app(self):
            return LoopbackApplication([
                (r"/static/(.*)", zs.StaticFileHandlerNoCache,
                 {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML}),
                (r"/", zs.WebSocketHandler, {"bridge": self}),
            ])

    return LoopbackBridge(host=host)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="meshcat server on a loopback address")
    parser.add_argument("--host", default="127.0.0.1")
    args = parser.parse_args(argv)
    addr = ipaddress.ip_address(args.host)
    if addr.version != 4 or not addr.is_loopback:
        print(f"refusing to serve on {args.host}: loopback IPv4 addresses only", file=sys.stderr)
        return 2
    bridge = _make_bridge(args.host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    _exit_with_parent()
    bridge.run()
    return 0


def _exit_with_parent(period_s: float = 1.0) -> None:
    """Stop serving when the process that started this server is gone (killed with SIGKILL, or
    a crash that skipped its clean-up): the server is never left listening as an orphan."""
    import os
    import threading

    parent = os.getppid()

    def watch():
        while True:
            if os.getppid() != parent:  # re-parented: the starter has died
                os._exit(0)
            threading.Event().wait(period_s)

    threading.Thread(target=watch, name="impctl-parent-watch", daemon=True).start()


if __name__ == "__main__":
    sys.exit(main())
