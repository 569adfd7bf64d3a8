"""An OpenAI-compatible chat-completions server on 127.0.0.1 for the LLM agent's tests:
``POST /v1/chat/completions`` answers the last user message (an observation of the text
environment) with the scripted text agent's commands, and counts tokens as words."""

from __future__ import annotations

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from reference_agents.text_agent import ScriptedPlanner


class StubServer:
    """``with StubServer(kb, rules) as server: server.base_url``; ``server.requests`` counts
    the requests answered; ``fail_first`` requests are refused with HTTP 503 first."""

    def __init__(self, kb, rules, fail_first: int = 0):
        self.planner = ScriptedPlanner(kb, rules)
        self.requests = 0
        self.failures = fail_first  # answer HTTP 503 to this many requests first
        self.lock = threading.Lock()
        stub = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):  # quiet
                return None

            def do_POST(self):
                if not self.path.endswith("/chat/completions"):
                    self.send_error(404)
                    return
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                with stub.lock:
                    fail = stub.failures > 0
                    stub.failures -= 1 if fail else 0
                if fail:
                    self.send_error(503, "warming up")
                    return
                observation = body["messages"][-1]["content"]
                with stub.lock:
                    commands = stub.planner.decide(observation)
                    stub.requests += 1
                if "You command" in observation.split("\n", 2)[1]:
                    content = "\n".join(f"{a}: {c}" for a, c in sorted(commands.items()))
                else:
                    content = next(iter(commands.values()), "wait")
                prompt = sum(len(m["content"].split()) for m in body["messages"])
                completion = len(content.split())
                reply = {
                    "id": f"stub-{stub.requests}",
                    "object": "chat.completion",
                    "created": 0,
                    "model": body["model"],
                    "choices": [
                        {
                            "index": 0,
                            "message": {"role": "assistant", "content": content},
                            "finish_reason": "stop",
                        }
                    ],
                    "usage": {
                        "prompt_tokens": prompt,
                        "completion_tokens": completion,
                        "total_tokens": prompt + completion,
                    },
                }
                data = json.dumps(reply).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def base_url(self) -> str:
        host, port = self.server.server_address[:2]
        return f"http://{host}:{port}/v1"

    def __enter__(self) -> StubServer:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def stop(self) -> None:
        self.server.shutdown()
        self.server.server_close()
        self.thread.join()
