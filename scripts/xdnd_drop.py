#!/usr/bin/env python3
"""Drop files onto an X11 window the way a file manager does (the XDND protocol, version 5),
so drag-and-drop import can be tried under Xvfb without a desktop.

Usage: DISPLAY=:97 scripts/xdnd_drop.py X Y FILE [FILE...]
X, Y are root-window pixels; the window under them must accept drops (XdndAware).
Needs python-xlib (`pip install python-xlib`).
"""
import sys
import time
from pathlib import Path
from urllib.parse import quote

from Xlib import X, display, protocol


def main() -> int:
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    x, y = int(sys.argv[1]), int(sys.argv[2])
    uris = "".join(f"file://{quote(str(Path(f).resolve()))}\r\n" for f in sys.argv[3:]).encode()
    d = display.Display()
    root = d.screen().root
    atom = lambda name: d.intern_atom(name)
    aware, uri_list = atom("XdndAware"), atom("text/uri-list")
    source = root.create_window(0, 0, 1, 1, 0, X.CopyFromParent)
    source.set_selection_owner(atom("XdndSelection"), X.CurrentTime)

    # The deepest window under the pointer that is XdndAware (or one of its ancestors).
    target, child = None, root
    while child:
        if child.get_full_property(aware, X.AnyPropertyType):
            target = child
        geometry = child.translate_coords(root, x, y)
        child = geometry.child if geometry.child else None
    if target is None:
        print(f"no XdndAware window at {x},{y}", file=sys.stderr)
        return 1

    def send(name, data):
        event = protocol.event.ClientMessage(window=target, client_type=atom(name), data=(32, data))
        target.send_event(event, event_mask=0)
        d.flush()

    send("XdndEnter", [source.id, 5 << 24, uri_list, 0, 0])
    send("XdndPosition", [source.id, 0, (x << 16) | y, X.CurrentTime, atom("XdndActionCopy")])
    deadline = time.time() + 10
    dropped = finished = False
    while time.time() < deadline and not finished:
        while d.pending_events():
            ev = d.next_event()
            if ev.type == X.ClientMessage and ev.client_type == atom("XdndStatus") and not dropped:
                accepted = ev.data[1][1] & 1
                if not accepted:
                    print("the window refused the drop", file=sys.stderr)
                    return 1
                send("XdndDrop", [source.id, 0, X.CurrentTime, 0, 0])
                dropped = True
            elif ev.type == X.SelectionRequest:
                ev.requestor.change_property(ev.property, ev.target, 8, uris)
                notify = protocol.event.SelectionNotify(
                    time=ev.time, requestor=ev.requestor, selection=ev.selection, target=ev.target, property=ev.property
                )
                ev.requestor.send_event(notify)
                d.flush()
            elif ev.type == X.ClientMessage and ev.client_type == atom("XdndFinished"):
                finished = True
        time.sleep(0.02)
    print("dropped" if finished else "no XdndFinished from the window (it may still have taken the drop)")
    return 0 if dropped else 1


if __name__ == "__main__":
    sys.exit(main())
