"""Local chat / vision-language model backend through transformers.

``model_path`` is a model directory (Qwen2.5, Qwen3, Qwen3-VL, Hermes, Llama 3.1, SmolLM2, ...)
or a single ``.gguf`` file (loaded with ``gguf_file=``; needs the ``gguf`` and ``accelerate``
packages: ``pip install 'clasp[gguf]'``). The prompt is built with the model's chat template,
``apply_chat_template(messages, tools=..., add_generation_prompt=True)``; generation is greedy and
the new text is parsed for Hermes-style ``<tool_call>`` blocks (and the other formats
:mod:`core.vlm.toolcall` knows). When the directory holds a processor with an image processor
and the observation has an image, the image is passed in the message content.

A chat template that ignores ``tools`` (it renders the same text with and without them, as
SmolLM2's does) is detected at load time, warned about, and replaced by the JSON protocol: the
tool schemas go into the system message and the model answers with one JSON object.
"""

from __future__ import annotations

import os
from pathlib import Path

from core.vlm.llm import ChatReasoner
from core.vlm.reasoner import ReasonerError, missing_setting
from core.vlm.toolcall import ParsedOutput, parse_tool_calls

__all__ = ["TransformersReasoner", "template_renders_tools"]

_PROBE_TOOL = {"type": "function", "function": {
    "name": "probe_tool_xq7", "description": "probe",
    "parameters": {"type": "object", "properties": {"x": {"type": "string"}},
                   "required": ["x"]}}}


def template_renders_tools(source) -> bool:
    """Whether ``source``'s chat template (a tokenizer or processor) renders a tool at all:
    the prompt with a probe tool must differ from the prompt without it, and name it."""
    msgs = [{"role": "user", "content": "hello"}]
    try:
        with_tools = source.apply_chat_template(msgs, tools=[_PROBE_TOOL], tokenize=False,
                                                add_generation_prompt=True)
    except Exception:  # a template that breaks on tools does not render them
        return False
    without = source.apply_chat_template(msgs, tokenize=False, add_generation_prompt=True)
    return with_tools != without and "probe_tool_xq7" in str(with_tools)


class TransformersReasoner(ChatReasoner):
    """Reasoner backed by a local transformers model (loaded lazily, once).

    Parameters
    ----------
    model_path : str, optional
        A model directory (model, tokenizer with a chat template, optionally a processor) or a
        ``.gguf`` file (default: ``CLASP_MODEL_PATH``).
    max_new_tokens : int
    retries : int
    device : str
    protocol : str or None
        ``tools``, ``json``, or None (default) to choose by whether the chat template renders
        tools.
    """

    name = "transformers"

    def __init__(self, model_path: str | None = None, max_new_tokens: int = 256,
                 retries: int = 2, device: str = "cpu", protocol: str | None = None) -> None:
        super().__init__(retries=retries, protocol=protocol or "tools")
        model_path = model_path or os.environ.get("CLASP_MODEL_PATH")
        if not model_path:
            raise missing_setting("transformers", "model_path")
        self.model_path = str(model_path)
        path = Path(self.model_path)
        self.gguf = path.suffix.lower() == ".gguf"
        if self.gguf and not path.is_file():
            raise ReasonerError(f"GGUF file {self.model_path!r} does not exist")
        if not self.gguf and not path.is_dir():
            raise ReasonerError(f"model directory {self.model_path!r} does not exist (give a "
                                "model directory or a .gguf file)")
        self.fixed_protocol = protocol
        self.max_new_tokens = int(max_new_tokens)
        self.device = device
        self._model = None
        self._tokenizer = None
        self._processor = None
        self.last_prompt: str = ""
        self.last_output: str = ""

    def _sources(self) -> tuple[str, dict]:
        """(directory, extra from_pretrained keywords) of the model."""
        if not self.gguf:
            return self.model_path, {}
        for pkg in ("gguf", "accelerate"):
            try:
                __import__(pkg)
            except ImportError as exc:
                raise ReasonerError(f"loading a GGUF file needs the {pkg!r} package: "
                                    "pip install 'clasp[gguf]'") from exc
        p = Path(self.model_path)
        return str(p.parent), {"gguf_file": p.name}

    def load(self) -> None:
        """Load tokenizer, processor (if any) and model; choose the protocol."""
        if self._model is not None:
            return
        import transformers as tf

        root, extra = self._sources()
        try:
            self._tokenizer = tf.AutoTokenizer.from_pretrained(root, **extra)
            config = tf.AutoConfig.from_pretrained(root, **extra)
            if getattr(config, "vision_config", None) is not None and not self.gguf:
                self._processor = tf.AutoProcessor.from_pretrained(root)
                self._model = tf.AutoModelForImageTextToText.from_pretrained(root)
            else:
                self._model = tf.AutoModelForCausalLM.from_pretrained(root, **extra)
        except (OSError, ValueError, KeyError, ImportError, RuntimeError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ReasonerError(f"{self.model_path}: cannot load the model ({first})") from exc
        if not getattr(self._tokenizer, "chat_template", None):
            raise ReasonerError(f"{self.model_path}: the tokenizer has no chat template")
        self._model.to(self.device).eval()
        if self.fixed_protocol is None:
            if template_renders_tools(self._processor or self._tokenizer):
                self.protocol = "tools"
            else:
                self.protocol = "json"
                self.warn(f"the chat template of {Path(self.model_path).name} ignores tools; "
                          "using the JSON-in-prompt protocol (tool schemas in the system "
                          "message)")

    def _messages(self, messages: list[dict], vision: bool) -> list[dict]:
        out = []
        for m in messages:
            if vision:
                content = [{"type": "text", "text": m["content"]}]
                if m.get("image"):
                    content.insert(0, {"type": "image", "path": m["image"]})
                out.append({"role": m["role"], "content": content})
            else:
                out.append({"role": m["role"], "content": m["content"]})
        return out

    def _conversation(self, user: str, obs, tools: list[dict]) -> list[dict]:
        self.load()  # the protocol is known once the template has been probed
        return super()._conversation(user, obs, tools)

    def _complete(self, messages: list[dict], tools: list[dict]) -> ParsedOutput:
        import torch

        self.load()
        vision = self._processor is not None and any(m.get("image") for m in messages)
        source = self._processor if vision else self._tokenizer
        msgs = self._messages(messages, vision)
        kw = {"tools": tools} if self.protocol == "tools" else {}
        self.last_prompt = source.apply_chat_template(msgs, tokenize=False,
                                                      add_generation_prompt=True, **kw)
        inputs = source.apply_chat_template(msgs, add_generation_prompt=True, tokenize=True,
                                            return_dict=True, return_tensors="pt", **kw)
        inputs = {k: v.to(self.device) for k, v in inputs.items()}
        n = inputs["input_ids"].shape[1]
        pad = self._tokenizer.pad_token_id
        if pad is None:
            pad = self._tokenizer.eos_token_id
        with torch.no_grad():
            out = self._model.generate(**inputs, max_new_tokens=self.max_new_tokens,
                                       do_sample=False, pad_token_id=pad)
        text = self._tokenizer.decode(out[0, n:], skip_special_tokens=False)
        for tok in self._tokenizer.all_special_tokens:
            if "tool_call" not in tok:
                text = text.replace(tok, "")
        self.last_output = text
        return parse_tool_calls(text)
